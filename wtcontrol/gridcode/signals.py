"""The test signals of the prequalification programmes, built from rates, targets and holds,
and the chain that turns a test frequency into what the farm's regulator measures.

::

    f_test(t) [Hz] --> F_FME(s) = 1/(T_FME s + 1) --> f_meas --> product law --> dP_req [MW]
        (FCR-TP 2025: a signal injected in software goes through the frequency-measurement
         model, FCR-TR v1.1 §4.4)

Every signal is piecewise linear: a list of corners ``(t, f)`` (a time given twice is a
step), sampled on a grid of ``dt`` with the corners added, so a ramp ends exactly where rate
and target put it.  :func:`fme` is the exact response of the first-order lag to such a
signal (no discretisation error).  The FCR-D ramp programme is built from its rates and
targets (:func:`wtcontrol.gridcode.editions.ramp_segments`): each ramp ends at start +
|df| / rate, and the next ramp starts at the programme's start time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .editions import (
    FFR_OPTIONS,
    FcrEdition,
    FfrEdition,
    GridcodeError,
    RfgParams,
    product,
    ramp_segments,
    sine_cycles,
)

__all__ = [
    "TestSignal",
    "piecewise_linear",
    "fme",
    "ramp_programme",
    "fcrn_steps",
    "sine_test",
    "ffr_step",
    "ffr_request",
    "rfg_test",
    "request",
    "DT",
]

#: sample time of the test signals [s]: the FCR-D logging rate of at least 10 Hz (FCR-TR
#: v1.1's logging requirements, as stated; not re-verified) and the simulation's output grid
DT = 0.1


@dataclass
class TestSignal:
    """A test frequency with its named marks and evaluation windows.

    Parameters
    ----------
    name : str
        The signal's name in reports (``"fcr-d-up ramp programme"``).
    kind : str
        ``"ramps"``, ``"steps"``, ``"sine"``, ``"ffr"`` or ``"rfg"``.
    t : numpy.ndarray
        Times [s], from 0, not decreasing (a time given twice is a step).
    f : numpy.ndarray
        The test frequency [Hz].
    marks : dict of str to float
        Named times [s] (ramp starts and ends, the 7.5-s mark, the FFR deadline).
    windows : dict of str to tuple of float
        Named intervals (t0, t1) [s] the requirements are judged on.
    meta : dict
        The signal's construction (levels, ramps, period ...); keys with a leading
        underscore are private caches.
    """

    name: str
    kind: str
    t: np.ndarray
    f: np.ndarray
    marks: dict[str, float] = field(default_factory=dict)
    windows: dict[str, tuple[float, float]] = field(default_factory=dict)
    meta: dict = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """The signal's length [s], its last time."""
        return float(self.t[-1])

    def public_meta(self) -> dict:
        """The signal's ``meta`` without the private caches, for result files.

        Returns
        -------
        dict
            The entries of ``meta`` whose keys do not start with an underscore.
        """
        return {k: v for k, v in self.meta.items() if not k.startswith("_")}


def piecewise_linear(corners: list[tuple[float, float]], dt: float = DT
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Sample the piecewise-linear signal through given corners on a grid, every corner kept.

    A time given twice is a step, which keeps both its values at the same time.

    Parameters
    ----------
    corners : list of tuple of float
        The corners (t [s], value), from t = 0, times not decreasing.
    dt : float
        The grid step [s] (default :data:`DT`, 0.1 s).

    Returns
    -------
    tuple of numpy.ndarray
        The times [s] and the values.

    Raises
    ------
    GridcodeError
        If there are fewer than two corners, the first is not at t = 0 or the times
        decrease.
    """
    tc = np.array([c[0] for c in corners], dtype=float)
    vc = np.array([c[1] for c in corners], dtype=float)
    if tc.size < 2 or np.any(np.diff(tc) < 0) or tc[0] != 0.0:
        raise GridcodeError("a test signal needs corners from t = 0 with times that do not "
                            "decrease")
    grid = np.arange(0.0, tc[-1] + dt, dt)
    ts, vs = [tc[0]], [vc[0]]
    eps = 1e-9
    for ta, va, tb, vb in zip(tc[:-1], vc[:-1], tc[1:], vc[1:], strict=True):
        if tb == ta:
            if vb != vs[-1]:  # a step (a repeated corner adds nothing)
                ts.append(tb)
                vs.append(vb)
            continue
        inner = grid[(grid > ta + eps) & (grid < tb - eps)]
        ts.extend(inner.tolist())
        vs.extend((va + (vb - va) * (inner - ta) / (tb - ta)).tolist())
        ts.append(tb)
        vs.append(vb)
    return np.array(ts), np.array(vs)


def fme(t: np.ndarray, f: np.ndarray, t_fme: float) -> np.ndarray:
    """The frequency-measurement model F_FME(s) = 1/(t_fme s + 1) of FCR-TR v1.1 §4.4, exactly.

    The lag's response to the piecewise-linear signal (t, f), starting at rest at f[0]: on
    each interval of length h with slope m, y(h) = f1 - m T + (y0 - f0 + m T) e^(-h/T).

    Parameters
    ----------
    t : numpy.ndarray
        Times [s], not decreasing (a repeated time is a step).
    f : numpy.ndarray
        The signal [Hz].
    t_fme : float
        The time constant T [s]; 0 or less: no lag.

    Returns
    -------
    numpy.ndarray
        The measured signal at the times ``t`` [Hz].
    """
    t = np.asarray(t, float)
    f = np.asarray(f, float)
    if t_fme <= 0:
        return f.copy()
    y = np.empty_like(f)
    y[0] = f[0]
    h = np.diff(t)
    a = np.exp(-h / t_fme)
    for i in range(h.size):
        if h[i] <= 0.0:  # a step: the lag's output does not jump
            y[i + 1] = y[i]
            continue
        m = (f[i + 1] - f[i]) / h[i]
        y[i + 1] = f[i + 1] - m * t_fme + (y[i] - f[i] + m * t_fme) * a[i]
    return y


# ------------------------------------------------------------------------------------------
# FCR-D ramp programme, FCR-N steps, sine tests
# ------------------------------------------------------------------------------------------
def ramp_programme(name: str = "fcr-d-up", endurance: bool = False,
                   ed: FcrEdition | None = None, dt: float = DT) -> TestSignal:
    """The FCR-D ramp programme of FCR-TP 2025, built from rates and targets.

    Marks: ``ramp{k}_start``, ``ramp{k}_end`` (built: start + abs(df)/rate) for k = 1..6;
    ``t_7p5`` = ramp 5's start + 7.5 s; ``nadir`` = ramp 1's start + 4.4 s.  Windows:
    ``ramp{k}`` from the start of ramp k to the start of ramp k + 1 (the end for 6).

    Parameters
    ----------
    name : str
        ``"fcr-d-up"`` or ``"fcr-d-down"`` (mirrored about f0).
    endurance : bool
        The endurance variant (ramp 3's level held :attr:`FcrEdition.d_endurance`).
    ed : FcrEdition, optional
        The edition (default ``FcrEdition()``).
    dt : float
        The sample step [s].

    Returns
    -------
    TestSignal
        The programme, ``kind`` ``"ramps"``.

    Raises
    ------
    GridcodeError
        If the product is not FCR-D, or a ramp would end after the next one starts.
    """
    ed = ed or FcrEdition()
    prod = product(name)
    if prod.name not in ("fcr-d-up", "fcr-d-down"):
        raise GridcodeError(f"the ramp programme is FCR-D's; {name!r} has none")
    segs = ramp_segments(prod.direction, endurance, ed)
    corners = [(0.0, segs[0].target_Hz)]
    marks: dict[str, float] = {}
    windows: dict[str, tuple[float, float]] = {}
    built = []
    level = segs[0].target_Hz
    for k, seg in enumerate(segs[1:], start=1):
        t_end = seg.start_s + abs(seg.target_Hz - level) / seg.rate_Hz_s
        nxt = segs[k + 1].start_s if k + 1 < len(segs) else seg.start_s + seg.duration_s
        if t_end > nxt + 1e-9:
            raise GridcodeError(f"ramp {k} ends at {t_end:.2f} s, after the next ramp's "
                                f"start {nxt:.2f} s: check the programme's rates and holds")
        corners += [(seg.start_s, level), (t_end, seg.target_Hz)]
        marks[f"ramp{k}_start"] = seg.start_s
        marks[f"ramp{k}_end"] = t_end
        windows[f"ramp{k}"] = (seg.start_s, nxt)
        built.append({"ramp": k, "label": seg.label, "start_s": seg.start_s,
                      "from_Hz": level, "target_Hz": seg.target_Hz,
                      "rate_Hz_s": seg.rate_Hz_s, "end_s": t_end, "next_start_s": nxt,
                      "source": seg.source})
        level = seg.target_Hz
    t_final = segs[-1].start_s + segs[-1].duration_s
    corners.append((t_final, level))
    marks["t_7p5"] = marks["ramp5_start"] + ed.t_req
    marks["nadir"] = marks["ramp1_start"] + ed.req4_nadir
    t, f = piecewise_linear(corners, dt)
    return TestSignal(f"{prod.name} ramp programme{' (endurance)' if endurance else ''}",
                      "ramps", t, f, marks, windows,
                      {"ramps": built, "endurance": endurance,
                       "note": "ramps built from rate and target: end = start + |df|/rate; "
                               "the next ramp starts at the programme's start time (FCR-TP "
                               "2025 prints end times that do not all equal this)"})


def fcrn_steps(endurance: bool = False, ed: FcrEdition | None = None,
               dt: float = DT) -> TestSignal:
    """The FCR-N step test of FCR-TP 2025.

    50.0 Hz 0.5 min, 49.95 Hz 0.5 min (backlash), 50.0 Hz 5 min, 49.9 Hz 5 min, 50.1 Hz 5 min
    (15 min in the endurance variant), 50.0 Hz 5 min; windows ``level{k}`` for each hold
    (k = 0..5).

    Parameters
    ----------
    endurance : bool
        The endurance variant (50.1 Hz held :attr:`FcrEdition.n_step_endurance`).
    ed : FcrEdition, optional
        The edition (default ``FcrEdition()``).
    dt : float
        The sample step [s].

    Returns
    -------
    TestSignal
        The test, ``kind`` ``"steps"``.
    """
    ed = ed or FcrEdition()
    levels = [
        (ed.f0, ed.n_step_short, "50.0 Hz"),
        (ed.f0 - ed.n_backlash, ed.n_step_short, "backlash step"),
        (ed.f0, ed.n_step_long, "50.0 Hz"),
        (ed.f0 - ed.n_band, ed.n_step_long, "full activation up"),
        (ed.f0 + ed.n_band, ed.n_step_endurance if endurance else ed.n_step_long,
         "full activation down"),
        (ed.f0, ed.n_step_long, "50.0 Hz"),
    ]
    corners = []
    windows = {}
    marks = {}
    t0 = 0.0
    for k, (lev, hold, _label) in enumerate(levels):
        corners += [(t0, lev), (t0 + hold, lev)]
        windows[f"level{k}"] = (t0, t0 + hold)
        marks[f"level{k}_start"] = t0
        t0 += hold
    t, f = piecewise_linear(corners, dt)
    return TestSignal(f"FCR-N step test{' (endurance)' if endurance else ''}", "steps", t,
                      f, marks, windows,
                      {"levels": [{"level": k, "f_Hz": lv, "hold_s": h, "label": lb}
                                  for k, (lv, h, lb) in enumerate(levels)],
                       "endurance": endurance})


#: hold at the sine test's centre before the sine starts [s]: chosen, five times the pitch
#: integral's leak (PitchParams.t_leak = 60 s), the farm's slowest settling
SINE_LEAD_S = 300.0
#: cycles run before the stationary cycles that are evaluated: chosen
SINE_SETTLE_CYCLES = 1


def sine_test(name: str, period: float, ed: FcrEdition | None = None, dt: float = DT,
              lead: float = SINE_LEAD_S, settle: int = SINE_SETTLE_CYCLES) -> TestSignal:
    """A sine test of FCR-TP 2025: 100 mHz about the product's centre frequency.

    The centre is 50.0 Hz (FCR-N), 49.7 Hz (FCR-D up) or 50.3 Hz (FCR-D down).  From f0 the
    frequency ramps to the centre at 0.1 Hz/s (chosen), holds ``lead`` s, runs ``settle``
    cycles and then the programme's stationary cycles
    (:func:`~wtcontrol.gridcode.editions.sine_cycles`); window ``stationary``: the evaluated
    cycles.

    Parameters
    ----------
    name : str
        The FCR product.
    period : float
        The sine period [s], positive.
    ed : FcrEdition, optional
        The edition (default ``FcrEdition()``).
    dt : float
        The sample step [s] (at most a hundredth of the period is used).
    lead : float
        The hold at the centre before the sine [s].
    settle : int
        Cycles run before the evaluated ones.

    Returns
    -------
    TestSignal
        The test, ``kind`` ``"sine"``.

    Raises
    ------
    GridcodeError
        If the product has no sine test or the period is not positive.
    """
    ed = ed or FcrEdition()
    prod = product(name)
    if prod.sine_centre_Hz is None:
        raise GridcodeError(f"{name!r} has no sine test")
    if not period > 0:
        raise GridcodeError(f"sine period must be positive, got {period!r} s")
    centre = prod.sine_centre_Hz
    # the ramp to the centre, built from a rate
    t_ramp = abs(centre - ed.f0) / 0.1
    t_sine = t_ramp + lead
    n_stat = sine_cycles(period)
    t_end = t_sine + (settle + n_stat) * period
    # sampled densely enough for the period: at least 100 samples a cycle
    step = min(dt, period / 100.0)
    ts = np.arange(0.0, t_end - t_sine + 1e-9, step)
    if ts[-1] < t_end - t_sine - 1e-9:
        ts = np.append(ts, t_end - t_sine)
    fs = centre - ed.sine_amplitude * np.sin(2 * np.pi * ts / period)
    head_t, head_f = piecewise_linear([(0.0, ed.f0), (t_ramp, centre), (t_sine, centre)],
                                      dt) if t_ramp > 0 else piecewise_linear(
        [(0.0, centre), (t_sine, centre)], dt)
    t = np.concatenate([head_t[:-1], t_sine + ts])
    f = np.concatenate([head_f[:-1], fs])
    t_stat = t_sine + settle * period
    # the input deviation x = centre - f rises first: its peaks at T/4 + k T
    return TestSignal(f"{prod.name} sine {period:g} s", "sine", t, f,
                      {"sine_start": t_sine, "stationary_start": t_stat},
                      {"stationary": (t_stat, t_end)},
                      {"period": period, "centre_Hz": centre,
                       "amplitude_Hz": ed.sine_amplitude, "cycles": n_stat,
                       "settle_cycles": settle, "lead_s": lead})


# ------------------------------------------------------------------------------------------
# FFR
# ------------------------------------------------------------------------------------------
def ffr_option(index_or_freq: float) -> tuple[float, float]:
    """An FFR activation option: (activation frequency [Hz], full activation within [s]),
    by index 0-2 or by its activation frequency (49.7, 49.6, 49.5)."""
    for f_act, t_act in FFR_OPTIONS:
        if abs(index_or_freq - f_act) < 1e-9:
            return f_act, t_act
    if isinstance(index_or_freq, int) and 0 <= index_or_freq < len(FFR_OPTIONS):
        return FFR_OPTIONS[index_or_freq]
    raise GridcodeError(f"FFR activation option {index_or_freq!r}: choose one of "
                        f"{[o[0] for o in FFR_OPTIONS]} Hz")


def ffr_step(option: float = 49.7, ffr: FfrEdition | None = None, f0: float = 50.0,
             dt: float = DT, t_step: float = 10.0) -> TestSignal:
    """The FFR test: a step from f0 to below the activation frequency, held, and back.

    Chosen (no FFR test profile was found; see :attr:`FfrEdition.step_below`): f0 for
    ``t_step`` s, a step to 0.1 Hz below the activation frequency held for the long support
    duration + 30 s, back to f0 for 60 s.

    Parameters
    ----------
    option : float
        The activation option: its frequency (49.7, 49.6 or 49.5 Hz) or its index 0-2.
    ffr : FfrEdition, optional
        The FFR edition (default ``FfrEdition()``).
    f0 : float
        The nominal frequency [Hz].
    dt : float
        The sample step [s].
    t_step : float
        The time of the step [s].

    Returns
    -------
    TestSignal
        The test, ``kind`` ``"ffr"``, with marks ``step``, ``crossing``, ``deadline`` and
        ``release`` and the window ``support``.

    Raises
    ------
    GridcodeError
        If ``option`` is not an FFR activation option.
    """
    ffr = ffr or FfrEdition()
    f_act, t_act = ffr_option(option)
    low = f_act - ffr.step_below
    hold = ffr.support_long + 30.0
    corners = [(0.0, f0), (t_step, f0), (t_step, low), (t_step + hold, low),
               (t_step + hold, f0), (t_step + hold + 60.0, f0)]
    t, f = piecewise_linear(corners, dt)
    return TestSignal(f"FFR step below {f_act:g} Hz", "ffr", t, f,
                      {"step": t_step, "crossing": t_step, "deadline": t_step + t_act,
                       "release": t_step + hold},
                      {"support": (t_step + t_act, t_step + t_act + ffr.support_short)},
                      {"f_act": f_act, "t_act": t_act, "low_Hz": low})


def ffr_request(t: np.ndarray, f_meas: np.ndarray, capacity: float, f_act: float,
                ffr: FfrEdition | None = None, t_act: float = 1.3,
                ramp_s: float | None = None) -> np.ndarray:
    """The FFR unit's requested power (chosen logic): the capacity, latched, held, ramped down.

    The capacity is requested from the first sample with the measured frequency below
    ``f_act`` (a latch), held until the support window after the activation deadline has
    passed (``t_act`` + the short support), then ramped down over ``ramp_s``; zero before.

    Parameters
    ----------
    t : numpy.ndarray
        Times [s].
    f_meas : numpy.ndarray
        The measured frequency [Hz].
    capacity : float
        The FFR capacity [MW].
    f_act : float
        The activation frequency [Hz].
    ffr : FfrEdition, optional
        The FFR edition (default ``FfrEdition()``).
    t_act : float
        The full-activation time [s].
    ramp_s : float, optional
        The ramp-down time [s] (default :attr:`FfrEdition.deactivation_s`).

    Returns
    -------
    numpy.ndarray
        The request at each time [MW].
    """
    ffr = ffr or FfrEdition()
    t = np.asarray(t, float)
    below = np.flatnonzero(np.asarray(f_meas) < f_act)
    out = np.zeros_like(t)
    if below.size == 0:
        return out
    ton = t[below[0]]
    t_hold = ton + t_act + ffr.support_short
    dur = max(ffr.deactivation_s if ramp_s is None else ramp_s, 1e-9)
    share = np.where(t < ton, 0.0, np.where(t <= t_hold, 1.0,
                                            np.clip(1.0 - (t - t_hold) / dur, 0.0, 1.0)))
    return capacity * share


# ------------------------------------------------------------------------------------------
# RfG
# ------------------------------------------------------------------------------------------
def rfg_test(name: str, rfg: RfgParams | None = None, f0: float = 50.0,
             dt: float = DT) -> TestSignal:
    """The steps and ramps of an RfG frequency mode's test, with the national parameters.

    RfG Arts. 47, 55: the response must move at least :attr:`RfgParams.test_share` of the
    maximum capacity; levels, holds and ramp rate are chosen (:class:`RfgParams`).  LFSM-O
    (LFSM-U mirrored): f0; a step to 0.05 Hz inside the threshold (no response expected); a
    step to the level that asks for the test share; f0; a ramp to that level; a ramp back.
    FSM: a step inside the deadband (if there is one), steps down and up to the level that
    asks for the test share, ramps.

    Parameters
    ----------
    name : str
        The mode: ``"lfsm-o"``, ``"lfsm-u"`` or ``"fsm"``.
    rfg : RfgParams, optional
        The modes' parameters (default ``RfgParams()``).
    f0 : float
        The nominal frequency [Hz].
    dt : float
        The sample step [s].

    Returns
    -------
    TestSignal
        The test, ``kind`` ``"rfg"``, one window per level and the levels in
        ``meta["levels"]``.

    Raises
    ------
    GridcodeError
        If ``name`` is not an RfG mode.
    """
    rfg = rfg or RfgParams()
    prod = product(name)
    if prod.family != "rfg":
        raise GridcodeError(f"{name!r} is not an RfG mode")
    h = rfg.hold
    r = rfg.ramp_rate
    corners: list[tuple[float, float]] = [(0.0, f0)]
    windows: dict[str, tuple[float, float]] = {}
    t0 = 60.0
    corners.append((t0, f0))

    def step(level, label, expect):
        nonlocal t0
        corners.extend([(t0, corners[-1][1]), (t0, level), (t0 + h, level)])
        windows[label] = (t0, t0 + h)
        levels.append({"label": label, "f_Hz": level, "start_s": t0, "kind": "step",
                       "expect": expect})
        t0 += h

    def ramp(level, label, expect):
        nonlocal t0
        frm = corners[-1][1]
        t1 = t0 + abs(level - frm) / r
        corners.extend([(t1, level), (t1 + h, level)])
        windows[label] = (t1, t1 + h)
        levels.append({"label": label, "f_Hz": level, "start_s": t0, "ramp_end_s": t1,
                       "kind": "ramp", "expect": expect})
        t0 = t1 + h

    levels: list[dict] = []
    if prod.name in ("lfsm-o", "lfsm-u"):
        sgn = 1.0 if prod.name == "lfsm-o" else -1.0
        thr = rfg.lfsm_o_threshold if sgn > 0 else rfg.lfsm_u_threshold
        droop = rfg.lfsm_o_droop if sgn > 0 else rfg.lfsm_u_droop
        beyond = thr + sgn * rfg.test_share * droop * f0
        step(thr - sgn * 0.05, "inside threshold", "none")
        step(beyond, "step beyond threshold", "droop")
        step(f0, "back to f0", "none")
        ramp(beyond, "ramp beyond threshold", "droop")
        ramp(f0, "ramp back", "none")
    else:
        db = rfg.fsm_deadband
        level = rfg.test_share * rfg.fsm_droop * f0 + db
        if db > 0:
            step(f0 + db / 2, "inside deadband", "none")
        step(f0 - level, "step down (more power)", "droop")
        step(f0, "back to f0", "none")
        step(f0 + level, "step up (less power)", "droop")
        step(f0, "back to f0 (2)", "none")
        ramp(f0 - level, "ramp down", "droop")
        ramp(f0, "ramp back", "none")
    t, f = piecewise_linear(corners, dt)
    return TestSignal(f"{prod.name} steps and ramps", "rfg", t, f,
                      {f"{lv['label']}": lv["start_s"] for lv in levels}, windows,
                      {"levels": levels})


# ------------------------------------------------------------------------------------------
def request(name: str, t: np.ndarray, f_meas: np.ndarray, capacity: float,
            ed: FcrEdition | None = None, rfg: RfgParams | None = None,
            ffr: FfrEdition | None = None, f_act: float | None = None,
            t_act: float = 1.3, ramp_s: float | None = None) -> np.ndarray:
    """The power a product asks of the farm at a measured frequency.

    FCR: the activation (-1 to 1) times ``capacity``; RfG: the droop law times ``capacity``
    (P_ref, the farm's maximum capacity); FFR: :func:`ffr_request`.

    Parameters
    ----------
    name : str
        The product.
    t : numpy.ndarray
        Times [s].
    f_meas : numpy.ndarray
        The measured frequency [Hz].
    capacity : float
        The capacity [MW] (RfG: P_ref).
    ed : FcrEdition, optional
        The FCR edition.
    rfg : RfgParams, optional
        The RfG modes' parameters.
    ffr : FfrEdition, optional
        The FFR edition.
    f_act : float, optional
        The FFR activation frequency [Hz] (required for FFR).
    t_act : float
        The FFR full-activation time [s].
    ramp_s : float, optional
        The FFR ramp-down time [s].

    Returns
    -------
    numpy.ndarray
        The request at each time [MW].

    Raises
    ------
    GridcodeError
        If the product is unknown, or FFR is asked without ``f_act``.
    """
    prod = product(name)
    if prod.family == "ffr":
        if f_act is None:
            raise GridcodeError("FFR needs its activation frequency f_act")
        return ffr_request(t, f_meas, capacity, f_act, ffr, t_act, ramp_s)
    return capacity * prod.activation(f_meas, ed, rfg)
