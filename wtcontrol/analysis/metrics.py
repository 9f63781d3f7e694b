"""Figures of merit for the thesis's comparisons (Ch. 6-7): energy, frequency, pitch, ramps.

Pure numpy functions on plain arrays: time ``t`` [s] (strictly increasing, not necessarily
uniform), frequency ``f`` [Hz], power ``p`` [MW or pu: the result carries the unit of ``p``],
pitch ``beta`` [deg].  Traces are taken as piecewise linear between samples, and every
integral, crossing time and ramp below is exact for that interpolation.  Every function
checks its inputs and raises ValueError naming the argument.

Thesis quantities: energy yield relative to MPPT at 0 deg (Tables 6.2, 6.3), frequency minimum
and maximum (Figs. 6.3, 6.7, 6.10, 6.11; 49.6 Hz MPPT dip, 49.9 Hz at 6 deg), pitch maxima
(~6 deg normal, ~10 deg extreme, Sec. 6.4), frequency below 0.9 pu (Sec. 7.2.3).
"""

from __future__ import annotations

import math
import threading

import numpy as np

__all__ = [
    "energy",
    "energy_mwh",
    "energy_yield",
    "fraction_outside_band",
    "max_abs_deviation",
    "max_pitch",
    "max_ramp",
    "nadir",
    "pitch_travel",
    "rocof_max",
    "std",
    "summary",
    "time_outside_band",
    "zenith",
]


#: arrays :func:`summary` has checked (ids, for the duration of its call in this thread):
#: the metrics it calls do not check the same 6000-sample arrays again
_CHECKED = threading.local()


def _checked(x: object, kind: str) -> bool:
    ids = getattr(_CHECKED, kind, None)
    return ids is not None and id(x) in ids


def _vec(name: str, x: object, min_len: int = 2) -> np.ndarray:
    if _checked(x, "vec") and x.size >= min_len:
        return x
    a = np.asarray(x, dtype=float)
    if a.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {a.shape}")
    if a.size < min_len:
        raise ValueError(f"{name} needs at least {min_len} samples, got {a.size}")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise ValueError(f"{name} is not finite at index {int(bad[0])}: {a[bad[0]]!r}")
    return a


def _time(t: object) -> np.ndarray:
    if _checked(t, "time"):
        return t
    a = _vec("t", t)
    bad = np.flatnonzero(np.diff(a) <= 0.0)
    if bad.size:
        i = int(bad[0]) + 1
        raise ValueError(f"t must be strictly increasing; t[{i}] = {a[i]!r} after {a[i - 1]!r}")
    return a


def _pair(t: object, y: object, name: str) -> tuple[np.ndarray, np.ndarray]:
    ta = _time(t)
    ya = _vec(name, y)
    if ya.size != ta.size:
        raise ValueError(f"t has {ta.size} samples but {name} has {ya.size}")
    return ta, ya


# ---------------------------------------------------------------------------- energy


def energy(t: object, p: object) -> float:
    """Trapezoidal integral of a power trace over time.

    Parameters
    ----------
    t : array_like
        Time [s], 1-D, strictly increasing, at least two samples.
    p : array_like
        Power, one sample per time [MW or pu].

    Returns
    -------
    float
        The energy [unit of p x s]: MJ (MW s) for p in MW, pu s for p in pu.

    Raises
    ------
    ValueError
        If ``t`` or ``p`` is not 1-D and finite, ``t`` is not strictly increasing, or their
        lengths differ.
    """
    ta, pa = _pair(t, p, "p")
    return float(np.sum(0.5 * (pa[1:] + pa[:-1]) * np.diff(ta)))


def energy_mwh(t: object, p_mw: object) -> float:
    """Energy of a power trace in MWh.

    Parameters
    ----------
    t : array_like
        Time [s], 1-D, strictly increasing.
    p_mw : array_like
        Power [MW], one sample per time.

    Returns
    -------
    float
        The trapezoidal integral of ``p_mw`` over ``t`` [MWh].

    Raises
    ------
    ValueError
        If the arrays are not 1-D and finite, ``t`` is not strictly increasing, or their
        lengths differ.
    """
    return energy(t, p_mw) / 3600.0


def energy_yield(t: object, p: object, t_ref: object, p_ref: object) -> float:
    """Energy of a run as a fraction of a reference run's energy.

    The yield of Tables 6.2-6.3 (energy relative to MPPT at 0 deg).  The two runs should cover
    the same time span.

    Parameters
    ----------
    t : array_like
        Time of the run [s], strictly increasing.
    p : array_like
        Power of the run [MW or pu].
    t_ref : array_like
        Time of the reference run [s], strictly increasing.
    p_ref : array_like
        Power of the reference run, in the unit of ``p``.

    Returns
    -------
    float
        The ratio of the two trapezoidal energies (0-1 for a deloaded run against MPPT).

    Raises
    ------
    ValueError
        If an array is malformed (see :func:`energy`), the runs' first or last times differ
        by more than the reference's largest time step, or the reference energy is not
        positive.
    """
    ta, _ = _pair(t, p, "p")
    tr, _ = _pair(t_ref, p_ref, "p_ref")
    tol = float(np.max(np.diff(tr)))
    if abs(ta[0] - tr[0]) > tol or abs(ta[-1] - tr[-1]) > tol:
        raise ValueError(
            f"runs cover different spans: [{ta[0]:g}, {ta[-1]:g}] s vs reference "
            f"[{tr[0]:g}, {tr[-1]:g}] s"
        )
    e_ref = energy(tr, p_ref)
    if not e_ref > 0.0:
        raise ValueError(f"reference energy must be positive, got {e_ref:g}")
    return energy(ta, p) / e_ref


# ---------------------------------------------------------------------------- frequency


def nadir(t: object, f: object) -> tuple[float, float]:
    """Minimum of a frequency trace and the time it is first reached.

    Parameters
    ----------
    t : array_like
        Time [s], strictly increasing.
    f : array_like
        Frequency, one sample per time [Hz].

    Returns
    -------
    tuple of float
        The minimum of ``f`` [unit of f] and the time of its first occurrence [s].

    Raises
    ------
    ValueError
        If the arrays are not 1-D and finite, ``t`` is not strictly increasing, or their
        lengths differ.
    """
    ta, fa = _pair(t, f, "f")
    i = int(np.argmin(fa))
    return float(fa[i]), float(ta[i])


def zenith(t: object, f: object) -> tuple[float, float]:
    """Maximum of a frequency trace and the time it is first reached.

    Parameters
    ----------
    t : array_like
        Time [s], strictly increasing.
    f : array_like
        Frequency, one sample per time [Hz].

    Returns
    -------
    tuple of float
        The maximum of ``f`` [unit of f] and the time of its first occurrence [s].

    Raises
    ------
    ValueError
        If the arrays are not 1-D and finite, ``t`` is not strictly increasing, or their
        lengths differ.
    """
    ta, fa = _pair(t, f, "f")
    i = int(np.argmax(fa))
    return float(fa[i]), float(ta[i])


def max_abs_deviation(f: object, f0: float = 50.0) -> float:
    """Largest deviation of the frequency from its nominal value, max abs(f - f0).

    Parameters
    ----------
    f : array_like
        Frequency samples [Hz], 1-D, finite, at least one.
    f0 : float
        The nominal frequency [Hz] (default 50, the Nordic system's).

    Returns
    -------
    float
        The largest absolute deviation [unit of f].

    Raises
    ------
    ValueError
        If ``f`` is empty, not 1-D or not finite.
    """
    fa = _vec("f", f, min_len=1)
    return float(np.max(np.abs(fa - f0)))


def std(f: object) -> float:
    """Standard deviation of the samples, unweighted by the time step.

    Parameters
    ----------
    f : array_like
        Samples [Hz or any unit], 1-D, finite, at least one.

    Returns
    -------
    float
        The population standard deviation (ddof = 0) [unit of f].

    Raises
    ------
    ValueError
        If ``f`` is empty, not 1-D or not finite.
    """
    return float(np.std(_vec("f", f, min_len=1)))


def rocof_max(t: object, f: object, window: float = 0.5) -> float:
    """Largest rate of change of frequency, as the least-squares slope over a sliding window.

    ``f`` is resampled (linear interpolation) onto a uniform grid of step window/10 spanning the
    record; on every run of 11 consecutive grid points (one window) the least-squares line is
    fitted, and the largest absolute slope is returned.  The regression suppresses the
    sample-to-sample noise of a plain difference.  A linear ramp gives its slope exactly; a
    sine A sin(w t) gives A sum(x_k sin(w x_k)) / sum(x_k^2) over the 11 offsets x_k, close
    to A w 3 (sin z - z cos z)/z^3 with z = w window/2 (-> A w for short windows).

    Parameters
    ----------
    t : array_like
        Time [s], strictly increasing; the record must be at least one window long.
    f : array_like
        Frequency, one sample per time [Hz].
    window : float
        The regression window [s] (default 0.5).

    Returns
    -------
    float
        The largest absolute slope [Hz/s].

    Raises
    ------
    ValueError
        If the arrays are malformed, ``window`` is not positive, or the record is shorter
        than the window.
    """
    ta, fa = _pair(t, f, "f")
    if not window > 0.0:
        raise ValueError(f"window must be positive, got {window!r}")
    span = ta[-1] - ta[0]
    if span < window * (1.0 - 1e-12):
        raise ValueError(f"record ({span:g} s) is shorter than the RoCoF window ({window:g} s)")
    m = 11
    h = window / (m - 1)
    n = int(math.floor(span / h * (1.0 + 1e-12))) + 1
    grid = ta[0] + h * np.arange(n)
    y = np.interp(grid, ta, fa)
    w = (np.arange(m) - 0.5 * (m - 1)) * h
    slopes = np.correlate(y, w / np.sum(w * w), mode="valid")
    return float(np.max(np.abs(slopes)))


def _frac_above(a: np.ndarray, b: np.ndarray, c: float) -> np.ndarray:
    """Fraction of each linear segment a -> b that lies strictly above level c."""
    above_a, above_b = a > c, b > c
    out = (above_a & above_b).astype(float)
    cross = np.flatnonzero(above_a != above_b)  # the few segments through the level
    if cross.size:
        ac, bc = a[cross], b[cross]  # ac != bc: one above c, the other not
        x = np.clip((c - ac) / (bc - ac), 0.0, 1.0)  # crossing position along the segment
        out[cross] = np.where(bc > ac, 1.0 - x, x)
    return out


def _frac_below(a: np.ndarray, b: np.ndarray, c: float) -> np.ndarray:
    """``_frac_above(-a, -b, -c)`` (the fraction strictly below c), negating only the
    segments through the level: the same floats (negation is exact)."""
    below_a, below_b = a < c, b < c
    out = (below_a & below_b).astype(float)
    cross = np.flatnonzero(below_a != below_b)
    if cross.size:
        ac, bc = -a[cross], -b[cross]
        x = np.clip((-c - ac) / (bc - ac), 0.0, 1.0)
        out[cross] = np.where(bc > ac, 1.0 - x, x)
    return out


def time_outside_band(t: object, f: object, lo: float = 49.9, hi: float = 50.1) -> float:
    """Time with the frequency below ``lo`` or above ``hi``, exact for linear interpolation.

    Crossings inside a step are located by linear interpolation between the samples; a sample
    exactly on a limit counts as inside.

    Parameters
    ----------
    t : array_like
        Time [s], strictly increasing.
    f : array_like
        Frequency, one sample per time [Hz].
    lo : float
        The band's lower limit [Hz] (default 49.9, the Nordic normal band).
    hi : float
        The band's upper limit [Hz] (default 50.1).

    Returns
    -------
    float
        The time outside the band [s].

    Raises
    ------
    ValueError
        If the arrays are malformed or ``lo`` is not below ``hi``.
    """
    ta, fa = _pair(t, f, "f")
    if not lo < hi:
        raise ValueError(f"band needs lo < hi, got {lo!r}, {hi!r}")
    a, b = fa[:-1], fa[1:]
    frac = _frac_above(a, b, hi) + _frac_below(a, b, lo)
    return float(np.sum(frac * np.diff(ta)))


def fraction_outside_band(t: object, f: object, lo: float = 49.9, hi: float = 50.1) -> float:
    """Fraction of the record with the frequency outside the band.

    Parameters
    ----------
    t : array_like
        Time [s], strictly increasing.
    f : array_like
        Frequency, one sample per time [Hz].
    lo : float
        The band's lower limit [Hz] (default 49.9).
    hi : float
        The band's upper limit [Hz] (default 50.1).

    Returns
    -------
    float
        :func:`time_outside_band` divided by the record length (0-1).

    Raises
    ------
    ValueError
        If the arrays are malformed or ``lo`` is not below ``hi``.
    """
    ta = _time(t)
    return time_outside_band(ta, f, lo, hi) / float(ta[-1] - ta[0])


# ---------------------------------------------------------------------------- pitch, power


def max_pitch(beta: object) -> float:
    """Largest pitch angle.

    Parameters
    ----------
    beta : array_like
        Pitch angle samples [deg], 1-D, finite, at least one.

    Returns
    -------
    float
        The maximum of ``beta`` [deg].

    Raises
    ------
    ValueError
        If ``beta`` is empty, not 1-D or not finite.
    """
    return float(np.max(_vec("beta", beta, min_len=1)))


def pitch_travel(t: object, beta: object) -> float:
    """Total pitch travel, the integral of abs(d beta/dt), a measure of the actuator's duty.

    Parameters
    ----------
    t : array_like
        Time [s], strictly increasing.
    beta : array_like
        Pitch angle, one sample per time [deg].

    Returns
    -------
    float
        The sum of the absolute changes of ``beta`` between samples [deg].

    Raises
    ------
    ValueError
        If the arrays are not 1-D and finite, ``t`` is not strictly increasing, or their
        lengths differ.
    """
    _, ba = _pair(t, beta, "beta")
    return float(np.sum(np.abs(np.diff(ba))))


def max_ramp(t: object, p: object, window: float) -> float:
    """Largest power change over a time window, max abs(p(s + window) - p(s)) over the record.

    Exact for linear interpolation: the difference is piecewise linear in s with breaks at the
    sample times and at the sample times minus ``window``, so it is evaluated there.

    Parameters
    ----------
    t : array_like
        Time [s], strictly increasing.
    p : array_like
        Power, one sample per time [MW or pu].
    window : float
        The ramp window [s], positive and no longer than the record.

    Returns
    -------
    float
        The largest absolute change [unit of p].

    Raises
    ------
    ValueError
        If the arrays are malformed, ``window`` is not positive, or it is longer than the
        record.
    """
    ta, pa = _pair(t, p, "p")
    return _max_ramp(ta, pa, window, None)


def _max_ramp(ta: np.ndarray, pa: np.ndarray, window: float, uniform: bool | None) -> float:
    """:func:`max_ramp` on checked arrays; ``uniform``: whether the steps are equal (to
    1e-9 of a step), None to test it here."""
    if not window > 0.0:
        raise ValueError(f"window must be positive, got {window!r}")
    t0, t1 = ta[0], ta[-1]
    if window > t1 - t0:
        raise ValueError(f"window ({window:g} s) is longer than the record ({t1 - t0:g} s)")
    # a uniform record whose window is a whole number k of steps (every simulation's output
    # grid): the breaks are the samples themselves, so the maximum is that of
    # p[i + k] - p[i] (the interpolation below gives the same to rounding, at ~4x the cost)
    n = ta.size
    dt = (t1 - t0) / (n - 1)
    k = round(window / dt)
    if k >= 1 and abs(k * dt - window) <= 1e-9 * window and (
            uniform if uniform is not None else np.ptp(np.diff(ta)) <= 1e-9 * dt):
        return float(np.max(np.abs(pa[k:] - pa[:-k])))
    s = np.concatenate([ta[ta + window <= t1], ta[ta - window >= t0] - window])
    d = np.interp(s + window, ta, pa) - np.interp(s, ta, pa)
    return float(np.max(np.abs(d)))


# ---------------------------------------------------------------------------- summary


def _band_key(lo: float, hi: float) -> str:
    return f"{lo:g}_{hi:g}".replace(".", "_").replace("-", "m")


def summary(
    t: object,
    f_Hz: object,
    p_MW: object,
    beta_deg: object,
    *,
    t_ref: object | None = None,
    p_ref_MW: object | None = None,
    f0_Hz: float = 50.0,
    band_Hz: tuple[float, float] = (49.9, 50.1),
    rocof_window_s: float = 0.5,
    ramp_windows_s: tuple[float, ...] = (1.0, 60.0),
) -> dict[str, float]:
    """All metrics of one run as a flat dict, units in the keys.

    Windows longer than the record give NaN for their ramp and RoCoF entries.

    Parameters
    ----------
    t : array_like
        Time [s], strictly increasing.
    f_Hz : array_like
        Frequency [Hz], one sample per time.
    p_MW : array_like
        Power [MW], one sample per time.
    beta_deg : array_like
        Pitch angle [deg], one sample per time.
    t_ref : array_like, optional
        Time of a reference run [s] (MPPT at 0 deg, Tables 6.2-6.3), for ``energy_yield``.
    p_ref_MW : array_like, optional
        Power of the reference run [MW]; given with ``t_ref`` or not at all.
    f0_Hz : float
        The nominal frequency [Hz] of ``max_abs_deviation_Hz`` (default 50).
    band_Hz : tuple of float
        The frequency band (lo, hi) [Hz] of the time outside (default 49.9-50.1 Hz).
    rocof_window_s : float
        The window [s] of :func:`rocof_max` (default 0.5).
    ramp_windows_s : tuple of float
        The windows [s] of :func:`max_ramp` (default 1 s and 60 s).

    Returns
    -------
    dict of str to float
        ``energy_MWh``, ``energy_yield`` (0-1; NaN without a reference run), ``nadir_Hz``,
        ``nadir_time_s``, ``zenith_Hz``, ``zenith_time_s``, ``max_abs_deviation_Hz``,
        ``f_std_Hz``, ``rocof_max_Hz_per_s``, ``time_outside_49_9_50_1_s`` and
        ``fraction_outside_49_9_50_1`` (named after the band), ``max_pitch_deg``,
        ``pitch_travel_deg``, ``p_mean_MW``, ``p_std_MW``, ``max_ramp_1s_MW`` and
        ``max_ramp_60s_MW`` (named after the windows).

    Raises
    ------
    ValueError
        If an array is malformed or their lengths differ, or only one of ``t_ref`` and
        ``p_ref_MW`` is given.

    Examples
    --------
    >>> import numpy as np
    >>> from wtcontrol.analysis.metrics import summary
    >>> t = np.linspace(0.0, 120.0, 1201)
    >>> m = summary(t, 50.0 - 0.2 * np.sin(t / 20.0), np.full_like(t, 30.0), np.zeros_like(t))
    >>> round(m["energy_MWh"], 3), round(m["nadir_Hz"], 2)
    (1.0, 49.8)
    """
    if t_ref is None and p_ref_MW is None:
        # a simulation's traces (contiguous float arrays): one compiled pass, the same floats
        fast = _summary_compiled(t, f_Hz, p_MW, beta_deg, f0_Hz, band_Hz, rocof_window_s,
                                 ramp_windows_s)
        if fast is not None:
            return fast
    ta, fa = _pair(t, f_Hz, "f_Hz")
    _, pa = _pair(ta, p_MW, "p_MW")
    _, ba = _pair(ta, beta_deg, "beta_deg")
    if (t_ref is None) != (p_ref_MW is None):
        raise ValueError("give both t_ref and p_ref_MW, or neither")
    _CHECKED.vec, _CHECKED.time = {id(ta), id(fa), id(pa), id(ba)}, {id(ta)}
    try:
        return _summary(ta, fa, pa, ba, t_ref, p_ref_MW, f0_Hz, band_Hz, rocof_window_s,
                        ramp_windows_s)
    finally:
        _CHECKED.vec = _CHECKED.time = None


#: the RoCoF regression's weights by window (:func:`rocof_max`'s ``w / np.sum(w * w)``)
_ROCOF_WEIGHTS: dict[float, tuple[float, np.ndarray]] = {}
#: more candidate windows than this for the largest RoCoF (a trace with many equal slopes,
#: such as a constant frequency): numpy's whole correlation instead of each window's
_ROCOF_CANDIDATES_MAX = 32


def _rocof_weights(window: float) -> tuple[float, np.ndarray]:
    """The grid step [s] and the least-squares slope weights of :func:`rocof_max`'s
    window, as it computes them."""
    got = _ROCOF_WEIGHTS.get(window)
    if got is None:
        m = 11
        h = window / (m - 1)
        w = (np.arange(m) - 0.5 * (m - 1)) * h
        got = (h, w / np.sum(w * w))
        if len(_ROCOF_WEIGHTS) < 16:
            _ROCOF_WEIGHTS[window] = got
    return got


def _is_trace(x: object) -> bool:
    return (type(x) is np.ndarray and x.dtype == np.float64 and x.ndim == 1
            and x.flags.c_contiguous)


def _summary_compiled(t, f, p, b, f0_Hz, band_Hz, rocof_window_s,
                      ramp_windows_s) -> dict[str, float] | None:
    """:func:`_summary` in one compiled pass (:mod:`wtcontrol.analysis._metrics_kernel`):
    the same floats; None where the numpy path must run (the JIT off, arrays that are not
    contiguous float64 traces of one length, a value that is not finite, times that do not
    increase, a band or window it would reject: it raises the error)."""
    if not (_is_trace(t) and _is_trace(f) and _is_trace(p) and _is_trace(b)):
        return None
    n = t.size
    if n < 2 or f.size != n or p.size != n or b.size != n:
        return None
    lo, hi = band_Hz
    if not lo < hi:
        return None
    from . import _metrics_kernel as mk

    if not mk.ready():  # not compiled yet (a short run): the numpy path, the same floats
        return None
    t0, t1 = float(t[0]), float(t[-1])
    span = t1 - t0
    n_grid, h, kern = 0, 0.0, _NO_WEIGHTS
    if rocof_window_s <= span:
        if not rocof_window_s > 0.0 or span < rocof_window_s * (1.0 - 1e-12):
            return None
        h, kern = _rocof_weights(rocof_window_s)
        n_grid = int(math.floor(span / h * (1.0 + 1e-12))) + 1
    # the ramps' windows as _max_ramp takes them: k samples of a uniform record
    dt = (t1 - t0) / (n - 1)
    ks = np.zeros(len(ramp_windows_s), dtype=np.int64)
    for r, w in enumerate(ramp_windows_s):
        if w <= span:
            if not w > 0.0:
                return None
            k = round(w / dt)
            if k >= 1 and abs(k * dt - w) <= 1e-9 * w:
                ks[r] = k
    (status, i, j, outside, e, travel, f_std, p_std, bmax, dt_spread, y, cand,
     ramps) = mk.summary_pass(t, f, p, b, float(lo), float(hi), n_grid, h, kern, ks)
    if status:
        return None
    if n_grid:
        if cand.size <= _ROCOF_CANDIDATES_MAX:
            m = kern.size
            rocof = max(float(np.abs(np.correlate(y[c:c + m], kern, mode="valid"))[0])
                        for c in cand)
        else:
            rocof = float(np.max(np.abs(np.correlate(y, kern, mode="valid"))))
    else:
        rocof = float("nan")
    fmin, fmax = float(f[i]), float(f[j])
    dev = max(abs(fmax - f0_Hz), abs(fmin - f0_Hz))
    out = _summary_dict(
        e, float("nan"), span, fmin, float(t[i]), fmax, float(t[j]), dev, float(f_std), rocof,
        _band_key(lo, hi), outside,
        # a largest pitch of zero: numpy's, whose sign of zero may be the other one's
        float(bmax) if bmax != 0.0 else float(np.max(b)), travel, float(p_std))
    uniform = bool(dt_spread <= 1e-9 * (span / (n - 1)))
    for r, w in enumerate(ramp_windows_s):
        name = f"max_ramp_{w:g}s_MW".replace(".", "_")
        if not w <= span:
            out[name] = float("nan")
        elif uniform and ks[r]:
            out[name] = float(ramps[r])
        else:
            out[name] = _max_ramp(t, p, w, uniform)
    return out


def _summary_dict(e, e_yield, span, fmin, t_min, fmax, t_max, dev, f_std, rocof, key,
                  outside, max_pitch_deg, travel, p_std) -> dict[str, float]:
    """The summary's entries (without the ramps) from its pieces, in the order the records
    and the sweep table keep: the one layout of the compiled and the numpy paths."""
    return {
        "energy_MWh": e / 3600.0,
        "energy_yield": e_yield,
        "nadir_Hz": fmin,
        "nadir_time_s": t_min,
        "zenith_Hz": fmax,
        "zenith_time_s": t_max,
        "max_abs_deviation_Hz": float(dev),
        "f_std_Hz": f_std,
        "rocof_max_Hz_per_s": rocof,
        f"time_outside_{key}_s": outside,
        f"fraction_outside_{key}": outside / span,
        "max_pitch_deg": max_pitch_deg,
        "pitch_travel_deg": travel,
        "p_mean_MW": e / span,
        "p_std_MW": p_std,
    }


_NO_WEIGHTS = np.zeros(1)


def _summary(ta, fa, pa, ba, t_ref, p_ref_MW, f0_Hz, band_Hz, rocof_window_s,
             ramp_windows_s) -> dict[str, float]:
    # the functions above, each difference and sum made once: the same operations on the
    # same arrays, so the same floats
    span = float(ta[-1] - ta[0])
    lo, hi = band_Hz
    if not lo < hi:
        raise ValueError(f"band needs lo < hi, got {lo!r}, {hi!r}")
    key = _band_key(lo, hi)
    dt = np.diff(ta)
    i, j = int(np.argmin(fa)), int(np.argmax(fa))
    fmin, fmax = float(fa[i]), float(fa[j])
    a, b = fa[:-1], fa[1:]
    outside = float(np.sum((_frac_above(a, b, hi) + _frac_below(a, b, lo)) * dt))
    e = float(np.sum(0.5 * (pa[1:] + pa[:-1]) * dt))  # energy(ta, pa)
    # max abs(f - f0): rounding is monotonic, so the largest and smallest f - f0 are those
    # of the largest and smallest f
    dev = max(abs(fmax - f0_Hz), abs(fmin - f0_Hz))
    out = _summary_dict(
        e, energy_yield(ta, pa, t_ref, p_ref_MW) if t_ref is not None else float("nan"),
        span, fmin, float(ta[i]), fmax, float(ta[j]), dev, std(fa),
        rocof_max(ta, fa, rocof_window_s) if rocof_window_s <= span else float("nan"),
        key, outside, max_pitch(ba), float(np.sum(np.abs(np.diff(ba)))), std(pa))
    uniform = None
    for w in ramp_windows_s:
        name = f"max_ramp_{w:g}s_MW".replace(".", "_")
        if not w <= span:
            out[name] = float("nan")
            continue
        if uniform is None:
            uniform = bool(np.ptp(dt) <= 1e-9 * (span / (ta.size - 1)))
        out[name] = _max_ramp(ta, pa, w, uniform)
    return out
