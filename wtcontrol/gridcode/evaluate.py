"""Each requirement with its value, its limit and pass/fail.

Time domain (FCR-TR v1.1): Req. 1 (stationary response within -5 %/+20 % of the
theoretical), Req. 2 (FCR-D: dP(7.5 s) >= 0.86 dP_ss,theo on ramp 5), Req. 3 (energy of the
first 7.5 s >= 3.2 s dP_ss,theo), no fall below dP(7.5 s) until the next ramp, Req. 4
(deactivation after ramps 1-2).  Frequency domain: the sine tests' gain (eq. 7) and phase
(eq. 8), Req. 8 (stability: the Nyquist curve of F G outside the circle of radius 0.43
about -1, Table 7's grid model), Req. 9 (performance: 0.95 |G/(1 + F G)| < |1/D(j w)|,
D(s) = 1/(70 s + 1), with the capacity reduction K_red where it fails), Req. 10 (dynamic
linearity).  FFR: activation, support, deactivation.  RfG: threshold or deadband, droop,
t1, t2.

All power responses are against the baseline and signed by the product's direction (an
upward product's response is positive).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .editions import FcrEdition, FfrEdition, GridModel, RfgParams

__all__ = [
    "Requirement",
    "fcr_d_requirements",
    "fcrn_requirements",
    "SinePoint",
    "sine_point",
    "interpolate_F",
    "nyquist_distance",
    "stability_requirement",
    "performance",
    "performance_requirement",
    "linearity_requirement",
    "ffr_requirements",
    "rfg_requirements",
    "ramp_first_order",
    "NO_FALL_TOLERANCE",
]

#: a fall after the 7.5-s mark smaller than this share of the capacity is not counted
#: (chosen: the simulation's resolution and the power measurement's; FCR-TR v1.1 §4 asks
#: +-0.5 % of the unit's power)
NO_FALL_TOLERANCE = 0.01
#: the stationary level of a hold: the mean over its last seconds [s] (chosen)
LEVEL_WINDOW_S = 10.0


@dataclass
class Requirement:
    """One requirement, judged: a value against a limit, with its unit, source and condition.

    Parameters
    ----------
    key : str
        The requirement's key (``"Req. 1"``, ``"Req. 8"``, ``"activation"``, ``"droop"``, ...).
    what : str
        What is measured, in words.
    value : float
        The measured value [unit].
    limit : float
        The limit [unit].
    relation : str
        ``">="`` or ``"<="``: how the value must stand to the limit.
    unit : str
        The unit of value and limit (``"-"`` for a ratio).
    source : str
        The document and section the limit comes from.
    condition : str
        The test condition (wind, deloading, variant).
    note : str
        A remark for reports.
    informative : bool
        Shown but not judged (does not count towards the verdict).
    """

    key: str
    what: str
    value: float
    limit: float
    relation: str
    unit: str
    source: str
    condition: str = ""
    note: str = ""
    informative: bool = False

    @property
    def passed(self) -> bool:
        """Whether the value stands to the limit as the relation asks; False for a missing value."""
        if self.value is None or not np.isfinite(self.value):
            return False
        return bool(self.value >= self.limit) if self.relation == ">=" else \
            bool(self.value <= self.limit)

    def as_dict(self) -> dict:
        """The requirement's fields and its verdict as a dict, for result files.

        Returns
        -------
        dict
            Every field and ``passed``.
        """
        d = asdict(self)
        d["passed"] = self.passed
        return d

    def row(self) -> str:
        """The requirement as one row of a Markdown table.

        Returns
        -------
        str
            ``| condition | key | what | value | limit | unit | verdict |``; the verdict
            ``pass``, ``**fail**`` or ``(shown)`` for an informative row.
        """
        verdict = ("pass" if self.passed else "**fail**") if not self.informative else (
            "(shown)")
        lim = f"{self.relation} {self.limit:.4g}"
        what = self.what.replace("|", "\\|")  # a bar inside a table cell
        return (f"| {self.condition} | {self.key} | {what} | {self.value:.4g} | {lim} | "
                f"{self.unit} | {verdict} |")


def _level(t, y, t1, window=LEVEL_WINDOW_S) -> float:
    m = (t >= t1 - window) & (t <= t1)
    return float(np.mean(y[m])) if m.any() else float(np.interp(t1, t, y))


def _at(t, y, ti) -> float:
    return float(np.interp(ti, t, y))


def _integral(t, y, t0, t1) -> float:
    """The integral of y over [t0, t1] (trapezoidal, the ends interpolated)."""
    m = (t > t0) & (t < t1)
    tt = np.r_[t0, t[m], t1]
    yy = np.r_[_at(t, y, t0), y[m], _at(t, y, t1)]
    return float(np.trapezoid(yy, tt))


# ------------------------------------------------------------------------------------------
# FCR-D: the ramp programme
# ------------------------------------------------------------------------------------------
def fcr_d_requirements(t, dp, capacity: float, marks: dict, windows: dict, direction: int,
                       ed: FcrEdition | None = None, condition: str = "") -> list[Requirement]:
    """Req. 1-4 and the no-fall rule of FCR-TR v1.1 on the FCR-D ramp programme's response.

    Parameters
    ----------
    t : array_like
        Times of the response [s].
    dp : array_like
        The response against the baseline [MW].
    capacity : float
        The capacity dP_ss,theo [MW] (full activation at ramps 3 and 5).
    marks : dict
        The test signal's marks [s] (``ramp5_start``, ``nadir``, ...:
        :func:`~wtcontrol.gridcode.signals.ramp_programme`).
    windows : dict
        The test signal's windows (``ramp1`` ... ``ramp6``) [s].
    direction : int
        +1 (FCR-D up) or -1 (down), the sign of the response.
    ed : FcrEdition, optional
        The edition (default ``FcrEdition()``).
    condition : str
        The test condition, for the rows.

    Returns
    -------
    list of Requirement
        Req. 1 (lower and upper limit), Req. 2, Req. 3, the no-fall rule after the 7.5-s
        mark and Req. 4.
    """
    ed = ed or FcrEdition()
    t = np.asarray(t, float)
    y = direction * np.asarray(dp, float)
    c = float(capacity)
    out = []
    # Req. 1: the stationary response at the end of ramp 3's hold (full activation)
    r3_end = windows["ramp3"][1]
    ss = _level(t, y, r3_end)
    out.append(Requirement("Req. 1", "stationary response at full activation (end of "
                           "ramp 3's hold) / dP_ss,theo", ss / c, ed.req1_lo, ">=", "-",
                           "FCR-TR v1.1 Req. 1 (as stated; not re-verified)", condition))
    out.append(Requirement("Req. 1", "the same, upper limit", ss / c, ed.req1_hi, "<=",
                           "-", "FCR-TR v1.1 Req. 1 (as stated; not re-verified)",
                           condition))
    # Req. 2, 3 on ramp 5
    t5 = marks["ramp5_start"]
    t75 = t5 + ed.t_req
    y0 = _at(t, y, t5)
    d75 = _at(t, y, t75) - y0
    out.append(Requirement("Req. 2", f"dP({ed.t_req:g} s after ramp 5's start) / "
                           "dP_ss,theo", d75 / c, ed.req2_share, ">=", "-",
                           "FCR-TR v1.1 Req. 2 (as stated; not re-verified)", condition))
    e75 = _integral(t, y - y0, t5, t75)
    out.append(Requirement("Req. 3", f"energy of the first {ed.t_req:g} s / dP_ss,theo",
                           e75 / c, ed.req3_energy, ">=", "s",
                           "FCR-TR v1.1 Req. 3 (as stated; not re-verified)", condition))
    t6 = windows["ramp5"][1]
    m = (t >= t75) & (t < t6)
    fall = float(d75 - (np.min(y[m]) - y0)) if m.any() else 0.0
    out.append(Requirement("no fall", f"largest fall below dP({ed.t_req:g} s) until ramp "
                           "6 / dP_ss,theo", fall / c, NO_FALL_TOLERANCE, "<=", "-",
                           "FCR-TR v1.1 (after 7.5 s the power must not fall below "
                           "dP(7.5 s) until the next ramp; as stated; not re-verified); "
                           "tolerance chosen (NO_FALL_TOLERANCE)", condition))
    # Req. 4: deactivation after ramps 1-2
    tn = marks["nadir"]
    yn = _at(t, y, tn)
    ref = min(abs(yn), ed.req4_share * c)
    m = (t >= tn) & (t <= tn + ed.req4_window)
    tt = t[m]
    ex = np.r_[0.0, np.cumsum(0.5 * ((y[m][1:] - ref) + (y[m][:-1] - ref)) * np.diff(tt))]
    e4 = float(np.max(ex)) if ex.size else 0.0
    out.append(Requirement("Req. 4", f"largest running integral of dP - min(|dP_nadir|, "
                           f"{ed.req4_share:g} dP_ss) over the {ed.req4_window:g} s after the "
                           f"nadir ({ed.req4_nadir:g} s after ramp 1) / dP_ss,theo",
                           e4 / c, ed.req4_energy, "<=", "s",
                           "FCR-TR v1.1 Req. 4 (as stated; not re-verified; the running "
                           "integral's maximum is our reading)", condition))
    return out


def fcrn_requirements(t, dp, capacity: float, windows: dict, ed: FcrEdition | None = None,
                      condition: str = "") -> tuple[list[Requirement], dict]:
    """Req. 1 of FCR-TR v1.1 on the FCR-N step test.

    The stationary response at 49.9 Hz and at 50.1 Hz against dP_ss,theo, and the backlash
    step's (49.95 Hz) against half of it (shown, not judged).

    Parameters
    ----------
    t : array_like
        Times of the response [s].
    dp : array_like
        The response against the baseline [MW].
    capacity : float
        The capacity dP_ss,theo [MW].
    windows : dict
        The step test's windows ``level0`` ... ``level5`` [s]
        (:func:`~wtcontrol.gridcode.signals.fcrn_steps`).
    ed : FcrEdition, optional
        The edition (default ``FcrEdition()``).
    condition : str
        The test condition, for the rows.

    Returns
    -------
    tuple of list of Requirement and dict
        The rows, and ``levels_MW`` (the stationary level of each hold), ``up_MW`` and
        ``down_MW`` (the responses at 49.9 and 50.1 Hz).
    """
    ed = ed or FcrEdition()
    t = np.asarray(t, float)
    y = np.asarray(dp, float)
    c = float(capacity)
    lv = {k: _level(t, y, w[1]) for k, w in windows.items()}
    base = 0.5 * (lv["level2"] + lv["level5"])  # the 50.0 Hz levels before and after
    up = lv["level3"] - base
    down = base - lv["level4"]
    src = "FCR-TR v1.1 Req. 1 (as stated; not re-verified)"
    out = []
    for what, val in (("stationary response at 49.9 Hz / dP_ss,theo", up),
                      ("stationary response at 50.1 Hz / dP_ss,theo", down)):
        out.append(Requirement("Req. 1", what, val / c, ed.req1_lo, ">=", "-", src,
                               condition))
        out.append(Requirement("Req. 1", what.replace("response", "response (upper)"),
                               val / c, ed.req1_hi, "<=", "-", src, condition))
    bl = (lv["level1"] - lv["level0"]) / (c * ed.n_backlash / ed.n_band)
    out.append(Requirement("backlash", "response to the 49.95 Hz step / its theoretical "
                           "value", bl, ed.req1_lo, ">=", "-",
                           "FCR-TP 2025 backlash step (shown, not a requirement here)",
                           condition, informative=True))
    return out, {"levels_MW": lv, "up_MW": up, "down_MW": down}


# ------------------------------------------------------------------------------------------
# Sine tests
# ------------------------------------------------------------------------------------------
@dataclass
class SinePoint:
    """One sine test evaluated by FCR-TP 2025's rules: gain, phase and linearity.

    Parameters
    ----------
    period : float
        The sine period [s].
    omega : float
        Its angular frequency [rad/s].
    gain : float
        The normalised gain (FCR-TP eq. 7) [-].
    phase_deg : float
        The phase from the peak times (eq. 8) [deg].
    phase_lsq_deg : float
        The phase from the least-squares sine fits [deg].
    linearity : float
        RMS(P - fitted sine) / std(fitted sine) (Req. 10) [-].
    amp_p_MW : float
        The power's fitted amplitude [MW].
    amp_f_Hz : float
        The input's fitted amplitude [Hz].
    """

    period: float
    omega: float
    gain: float
    phase_deg: float
    phase_lsq_deg: float
    linearity: float
    amp_p_MW: float
    amp_f_Hz: float

    @property
    def F(self) -> complex:
        """The point of F(j omega): gain times exp(j phase), with the peak-time phase."""
        return self.gain * np.exp(1j * np.deg2rad(self.phase_deg))


def _fit(t, y, w):
    M = np.column_stack([np.ones_like(t), np.cos(w * t), np.sin(w * t)])
    coef, *_ = np.linalg.lstsq(M, y, rcond=None)
    return coef, M @ coef


def _peaks(t, y, period, t0, n):
    """Peak time of y in each cycle [t0 + i T, t0 + (i+1) T), refined by a parabola."""
    out = []
    for i in range(n):
        m = np.flatnonzero((t >= t0 + i * period) & (t < t0 + (i + 1) * period))
        if m.size < 3:
            continue
        j = m[int(np.argmax(y[m]))]
        if 0 < j < t.size - 1 and t[j + 1] > t[j] > t[j - 1]:
            y0, y1, y2 = y[j - 1], y[j], y[j + 1]
            den = y0 - 2 * y1 + y2
            dt = 0.5 * (t[j + 1] - t[j - 1])
            shift = 0.5 * (y0 - y2) / den * dt if den != 0 else 0.0
            out.append(t[j] + float(np.clip(shift, -dt, dt)))
        else:
            out.append(t[j])
    return np.array(out)


def sine_point(t, x, y, period: float, window: tuple[float, float], norm: float
               ) -> SinePoint:
    """Gain and phase of a response to a sine test over its stationary window (FCR-TP 2025).

    Gain (eq. 7): (A_P / A_f) / ``norm``, the amplitudes from a least-squares sine fit over
    the window.  Phase (eq. 8): -360 deg times the mean delay of the power's peaks after the
    input's, one per cycle; the least-squares phase beside it.  Linearity (Req. 10):
    RMS(y - fitted sine) / std(fitted sine).

    Parameters
    ----------
    t : array_like
        Times [s].
    x : array_like
        The input deviation f_ref - f [Hz].
    y : array_like
        The response [MW].
    period : float
        The sine period [s].
    window : tuple of float
        The stationary window (t0, t1) [s].
    norm : float
        The stationary response per Hz, dP_ss / df_X [MW/Hz].

    Returns
    -------
    SinePoint
        The evaluated point.
    """
    t = np.asarray(t, float)
    m = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    tt, xx, yy = t[m], np.asarray(x, float)[m], np.asarray(y, float)[m]
    w = 2 * np.pi / period
    cx, fx = _fit(tt, xx, w)
    cy, fy = _fit(tt, yy, w)
    ax = float(np.hypot(cx[1], cx[2]))
    ay = float(np.hypot(cy[1], cy[2]))
    # phase of a cos + b sin = A cos(w t - phi0): phi0 = atan2(b, a)
    ph_x = np.arctan2(cx[2], cx[1])
    ph_y = np.arctan2(cy[2], cy[1])
    lsq = float(np.rad2deg(np.angle(np.exp(-1j * (ph_y - ph_x)))))
    n = int(round((window[1] - window[0]) / period))
    px = _peaks(tt, xx, period, window[0], n)
    py = _peaks(tt, yy, period, window[0], n)
    k = min(px.size, py.size)
    if k:
        d = py[:k] - px[:k]
        d = (d + period / 2) % period - period / 2  # delays in (-T/2, T/2]
        ph = float(-360.0 * np.mean(d) / period)
        # unwrap towards the least-squares phase (a lag beyond 180 deg)
        ph += 360.0 * np.round((lsq - ph) / 360.0)
    else:
        ph = lsq
    resid = yy - fy
    std_fit = ay / np.sqrt(2.0)
    lin = float(np.sqrt(np.mean(resid**2)) / std_fit) if std_fit > 0 else np.inf
    gain = (ay / ax) / norm if ax > 0 and norm else np.nan
    return SinePoint(period, w, gain, ph, lsq, lin, ay, ax)


def interpolate_F(points: list[SinePoint], omega: np.ndarray) -> np.ndarray:
    """F between the tested frequencies: log-gain and unwrapped phase linear in log(omega).

    The curve "interpolated between the test points" of FCR-TR v1.1 Req. 8.

    Parameters
    ----------
    points : list of SinePoint
        The evaluated sine tests.
    omega : numpy.ndarray
        Angular frequencies [rad/s], inside the tested range.

    Returns
    -------
    numpy.ndarray
        F(j omega), complex.
    """
    pts = sorted(points, key=lambda p: p.omega)
    lw = np.log([p.omega for p in pts])
    lg = np.log([p.gain for p in pts])
    ph = np.unwrap(np.deg2rad([p.phase_deg for p in pts]))
    lo = np.log(np.asarray(omega, float))
    return np.exp(np.interp(lo, lw, lg)) * np.exp(1j * np.interp(lo, lw, ph))


def nyquist_distance(F: np.ndarray, G: np.ndarray, omega: np.ndarray) -> tuple[float, float]:
    """The smallest distance abs(1 + F G) of the Nyquist curve from -1 and where it is reached.

    Parameters
    ----------
    F : numpy.ndarray
        The unit's F(j omega), complex.
    G : numpy.ndarray
        The grid model's G(j omega), complex.
    omega : numpy.ndarray
        The angular frequencies [rad/s].

    Returns
    -------
    tuple of float
        The smallest distance [-] and the omega where it is reached [rad/s].
    """
    d = np.abs(1.0 + np.asarray(F) * np.asarray(G))
    i = int(np.argmin(d))
    return float(d[i]), float(np.asarray(omega)[i])


def stability_requirement(F: np.ndarray, omega: np.ndarray, grid: GridModel,
                          ed: FcrEdition | None = None, condition: str = "",
                          what: str = "") -> Requirement:
    """Req. 8 of FCR-TR v1.1: the Nyquist curve of F G stays outside a circle about -1.

    The circle's radius is 0.43 (:attr:`FcrEdition.stab_radius`); a distance of 0.43 x 0.95 is
    accepted (:attr:`FcrEdition.stab_accept`).

    Parameters
    ----------
    F : numpy.ndarray
        The unit's F(j omega), complex.
    omega : numpy.ndarray
        The angular frequencies [rad/s].
    grid : GridModel
        The stability grid model (Table 7).
    ed : FcrEdition, optional
        The edition (default ``FcrEdition()``).
    condition : str
        The test condition, for the row.
    what : str
        Which F (simulated or linear), for the row.

    Returns
    -------
    Requirement
        The smallest distance against the accepted radius.
    """
    ed = ed or FcrEdition()
    G = grid(1j * np.asarray(omega), ed)
    d, w = nyquist_distance(F, G, omega)
    return Requirement("Req. 8", f"smallest distance of F G from -1 ({grid.name}; {what}; "
                       f"at {w:.3g} rad/s)", d, ed.stab_radius * ed.stab_accept, ">=", "-",
                       "FCR-TR v1.1 Req. 8, §3.2-3.3, Table 7 (as stated; not re-verified); "
                       f"limit 0.43 x {ed.stab_accept:g} accepted", condition,
                       note=f"omega_min_distance={w:.4g}")


def performance(F: np.ndarray, omega: np.ndarray, grid: GridModel,
                ed: FcrEdition | None = None) -> np.ndarray:
    """Req. 9's measure 0.95 abs(G/(1 + F G)) abs(D(j omega)), which must stay below 1.

    Parameters
    ----------
    F : numpy.ndarray
        The unit's F(j omega), complex.
    omega : numpy.ndarray
        The angular frequencies [rad/s].
    grid : GridModel
        The performance grid model (Table 7).
    ed : FcrEdition, optional
        The edition, for the margin 0.95 and D(s) = 1/(T_D s + 1) (default ``FcrEdition()``).

    Returns
    -------
    numpy.ndarray
        The measure at each ``omega`` [-].
    """
    ed = ed or FcrEdition()
    s = 1j * np.asarray(omega)
    G = grid(s, ed)
    D = 1.0 / (ed.t_d * s + 1.0)
    return ed.perf_margin * np.abs(G / (1.0 + F * G)) * np.abs(D)


def performance_requirement(F: np.ndarray, omega: np.ndarray, grid: GridModel,
                            k_red_min: float, ed: FcrEdition | None = None,
                            condition: str = "", what: str = ""
                            ) -> tuple[Requirement, float]:
    """Req. 9 of FCR-TR v1.1 and the capacity reduction K_red.

    K_red is the largest K in [``k_red_min``, 1] for which the reduced capacity's response
    F / K passes (by bisection).

    Parameters
    ----------
    F : numpy.ndarray
        The unit's F(j omega), complex.
    omega : numpy.ndarray
        The angular frequencies [rad/s].
    grid : GridModel
        The performance grid model (Table 7).
    k_red_min : float
        The least reduction allowed (FCR-N 0.9, FCR-D 0.75).
    ed : FcrEdition, optional
        The edition (default ``FcrEdition()``).
    condition : str
        The test condition, for the row.
    what : str
        Which F (simulated or linear), for the row.

    Returns
    -------
    tuple of Requirement and float
        The requirement (the largest measure against 1) and K_red: 1 if F passes, NaN if
        no K in the range does.
    """
    ed = ed or FcrEdition()
    r = performance(F, omega, grid, ed)
    worst = float(np.max(r))
    k_red = 1.0
    if worst >= 1.0:
        if float(np.max(performance(F / k_red_min, omega, grid, ed))) >= 1.0:
            k_red = float("nan")
        else:
            lo, hi = k_red_min, 1.0
            for _ in range(40):
                mid = 0.5 * (lo + hi)
                if float(np.max(performance(F / mid, omega, grid, ed))) < 1.0:
                    lo = mid
                else:
                    hi = mid
            k_red = lo
    req = Requirement("Req. 9", f"largest 0.95 |G/(1+FG)| |D| ({grid.name}; {what})",
                      worst, 1.0, "<=", "-",
                      "FCR-TR v1.1 Req. 9, §3.2-3.3, D(s) = 1/(70 s + 1) (as stated; not "
                      "re-verified)", condition,
                      note=f"K_red={k_red:.4g}" if np.isfinite(k_red) else "K_red: none")
    # passing with a reduced capacity is a pass of the reduced capacity
    if worst >= 1.0 and np.isfinite(k_red):
        req.note += f"; passes with the capacity reduced by K_red = {k_red:.3f}"
    return req, k_red


def linearity_requirement(points: list[SinePoint], ed: FcrEdition | None = None,
                          condition: str = "") -> Requirement:
    """Req. 10 of FCR-TR v1.1: the worst period's RMS(P - fitted sine) / std(fitted sine).

    Parameters
    ----------
    points : list of SinePoint
        The evaluated sine tests.
    ed : FcrEdition, optional
        The edition (default ``FcrEdition()``).
    condition : str
        The test condition, for the row.

    Returns
    -------
    Requirement
        The worst period's ratio against :attr:`FcrEdition.linearity_max`.
    """
    ed = ed or FcrEdition()
    worst = max(points, key=lambda p: p.linearity)
    return Requirement("Req. 10", f"dynamic linearity, worst period ({worst.period:g} s): "
                       "RMS(P - fitted sine) / std(fitted sine)", worst.linearity,
                       ed.linearity_max, "<=", "-",
                       "FCR-TR v1.1 Req. 10 (as stated; not re-verified)", condition)


# ------------------------------------------------------------------------------------------
# FFR
# ------------------------------------------------------------------------------------------
def ffr_requirements(t, dp, capacity: float, marks: dict, f_act: float, t_act: float,
                     ffr: FfrEdition | None = None, condition: str = ""
                     ) -> tuple[list[Requirement], dict]:
    """The FFR requirements (Fingrid): full activation by the deadline and support from there.

    The support lasts 5 s if the deactivation is at most 20 % of the capacity per second,
    else 30 s.  The deliverable FFR capacity is the smallest response over the 5 s from the
    deadline.

    Parameters
    ----------
    t : array_like
        Times of the response [s].
    dp : array_like
        The response against the baseline [MW].
    capacity : float
        The FFR capacity tested [MW].
    marks : dict
        The test signal's marks [s] (``deadline``: :func:`~wtcontrol.gridcode.signals.ffr_step`).
    f_act : float
        The activation frequency [Hz].
    t_act : float
        The full-activation time [s].
    ffr : FfrEdition, optional
        The FFR edition (default ``FfrEdition()``).
    condition : str
        The test condition, for the rows.

    Returns
    -------
    tuple of list of Requirement and dict
        The rows (activation, support, deactivation rate) and ``dp_deadline_MW``,
        ``dp_support_min_MW``, ``deactivation_rate_per_s``, ``support_needed_s``,
        ``deliverable_MW`` and ``recovery_dip_MW``.
    """
    ffr = ffr or FfrEdition()
    t = np.asarray(t, float)
    y = np.asarray(dp, float)
    c = float(capacity)
    t_dl = marks["deadline"]
    at_dl = _at(t, y, t_dl)

    def smallest(t0, t1):
        m = (t >= t0) & (t <= t1)
        return float(np.min(y[m])) if m.any() else _at(t, y, t0)

    short = smallest(t_dl, t_dl + ffr.support_short)
    # deactivation: the fastest fall over 1 s after the short support, per capacity
    m2 = t >= t_dl + ffr.support_short
    tt, yy = t[m2], y[m2]
    fall = 0.0
    if tt.size > 11:
        step = max(int(round(1.0 / np.median(np.diff(tt)))), 1)
        fall = float(np.max(yy[:-step] - yy[step:]))
    rate = fall / c if c > 0 else 0.0
    need = ffr.support_short if rate <= ffr.deact_rate else ffr.support_long
    sup = smallest(t_dl, t_dl + need)
    src = "FFR (Fingrid; checked)"
    out = [
        Requirement("activation", f"dP at the deadline ({t_act:g} s after f < {f_act:g} "
                    "Hz) / capacity", at_dl / c, 1.0 - NO_FALL_TOLERANCE, ">=", "-", src,
                    condition, note="tolerance chosen (NO_FALL_TOLERANCE)"),
        Requirement("support", f"smallest dP over the {need:g} s after the deadline / "
                    "capacity", sup / c, 1.0 - NO_FALL_TOLERANCE, ">=", "-", src + (
                        "; 5 s as the deactivation is within 20 %/s" if need ==
                        ffr.support_short else "; 30 s as the deactivation is faster than "
                        "20 %/s"), condition),
        Requirement("deactivation", "fastest fall over 1 s after the 5-s support / capacity "
                    "(above 20 %/s the support must last 30 s)", rate, ffr.deact_rate, "<=",
                    "1/s", src, condition, informative=True),
    ]
    after = t > t_dl + need
    dip = float(np.min(y[after])) if after.any() else 0.0
    return out, {"dp_deadline_MW": at_dl, "dp_support_min_MW": sup,
                 "deactivation_rate_per_s": rate, "support_needed_s": need,
                 "deliverable_MW": max(min(at_dl, short), 0.0), "recovery_dip_MW": dip}


# ------------------------------------------------------------------------------------------
# RfG
# ------------------------------------------------------------------------------------------
def rfg_requirements(name: str, t, dp, dp_theo, levels: list[dict], windows: dict,
                     p_ref: float, rfg: RfgParams | None = None, condition: str = ""
                     ) -> list[Requirement]:
    """The requirements of an RfG frequency mode on its steps and ramps.

    At each level that expects a response, the measured droop against the set one and the
    step's t1 and t2; at each level that expects none, abs(dP) against the tolerance.

    Parameters
    ----------
    name : str
        The mode (``"lfsm-o"``, ``"lfsm-u"`` or ``"fsm"``).
    t : array_like
        Times of the response [s].
    dp : array_like
        The response against the baseline [MW].
    dp_theo : array_like
        The droop law's response to the test frequency [MW].
    levels : list of dict
        The test's levels (:func:`~wtcontrol.gridcode.signals.rfg_test`'s ``meta["levels"]``).
    windows : dict
        The test's windows, one per level [s].
    p_ref : float
        The reference power P_ref [MW] (the farm's maximum capacity).
    rfg : RfgParams, optional
        The modes' parameters (default ``RfgParams()``).
    condition : str
        The test condition, for the rows.

    Returns
    -------
    list of Requirement
        The rows, level by level.
    """
    rfg = rfg or RfgParams()
    t = np.asarray(t, float)
    y = np.asarray(dp, float)
    th = np.asarray(dp_theo, float)
    out = []
    src = "RfG Arts. 13, 15, Tables 4-5 (not re-verified); tolerances chosen (RfgParams)"
    for lv in levels:
        w = windows[lv["label"]]
        got = _level(t, y, w[1])
        want = _level(t, th, w[1])
        if lv["expect"] == "none":
            out.append(Requirement("threshold" if name != "fsm" else "deadband",
                                   f"|dP| at {lv['f_Hz']:.3f} Hz ({lv['label']}) / P_ref",
                                   abs(got) / p_ref, rfg.deadband_tolerance, "<=", "-", src,
                                   condition))
            continue
        ratio = got / want if want else np.nan
        out.append(Requirement("droop", f"steady dP / the droop law's at {lv['f_Hz']:.3f} Hz "
                               f"({lv['label']})", ratio, 1.0 - rfg.droop_tolerance, ">=",
                               "-", src, condition))
        out.append(Requirement("droop", "the same, upper limit", ratio,
                               1.0 + rfg.droop_tolerance, "<=", "-", src, condition))
        if lv["kind"] == "step":
            t0 = lv["start_s"]
            m = (t >= t0) & (t <= w[1])
            yy = y[m] * np.sign(want)
            tt = t[m]
            ss = abs(want)

            def first(share, yy=yy, tt=tt, ss=ss, t0=t0):
                hit = np.flatnonzero(yy >= share * ss)
                return float(tt[hit[0]] - t0) if hit.size else np.inf

            out.append(Requirement("t1", f"initial delay: time to {rfg.t1_share:.0%} of the "
                                   f"droop law's step ({lv['label']})", first(rfg.t1_share),
                                   rfg.t1, "<=", "s", src, condition))
            out.append(Requirement("t2", f"full activation: time to {rfg.t2_share:.0%} "
                                   f"({lv['label']})", first(rfg.t2_share), rfg.t2, "<=",
                                   "s", src, condition))
    return out


# ------------------------------------------------------------------------------------------
# An ideal unit: the closed forms the tests check the evaluation against
# ------------------------------------------------------------------------------------------
def ramp_first_order(t, t_ramp: float, tau: float):
    """Closed-form response of 1/(tau s + 1) to a ramp from 0 to 1, held at 1, and its integral.

    The ramp rises over [0, t_ramp] and is held at 1 afterwards.

    Parameters
    ----------
    t : array_like
        Times [s].
    t_ramp : float
        The ramp's length [s].
    tau : float
        The time constant [s].

    Returns
    -------
    tuple of numpy.ndarray
        The response (closed form) and its integral from 0 to t [s].
    """
    t = np.asarray(t, float)
    tr, T = float(t_ramp), float(tau)

    def ramp(x):  # response to the unit-slope ramp x/tr from 0
        x = np.maximum(x, 0.0)
        return (x - T * (1 - np.exp(-x / T))) / tr

    def ramp_int(x):
        x = np.maximum(x, 0.0)
        return (0.5 * x**2 - T * x + T**2 * (1 - np.exp(-x / T))) / tr

    y = ramp(t) - ramp(t - tr)
    e = ramp_int(t) - ramp_int(t - tr)
    return y, e
