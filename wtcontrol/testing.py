"""Assertions for users' own tests: write pytest tests of a regulator
against grid-code style requirements.

Each ``check_*`` returns a :class:`Check` -- true when the requirement holds, with a message
that says what was measured, against which limit, by how much it fails and when -- and each
``assert_*`` raises ``AssertionError`` with that message::

    from wtcontrol.testing import assert_frequency_in_band, assert_nadir_above

    def test_my_regulator():
        res = simulate(build_island(regulator=my_reg), inputs, 600.0)
        assert_frequency_in_band(res, 49.5, 50.5, share=0.99)
        assert_nadir_above(res, 49.0)

Frequencies in Hz, powers as the result holds them, fractions 0-1 (percent only in the
messages).  Metrics are those of :mod:`wtcontrol.analysis.metrics` (piecewise-linear traces).
"""

from __future__ import annotations

import functools
import inspect
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .analysis import metrics
from .core.signals import F_NOMINAL_HZ

__all__ = [
    "Check",
    "check_frequency_in_band",
    "check_nadir_above",
    "check_rocof_below",
    "check_energy_yield",
    "check_stable",
    "assert_frequency_in_band",
    "assert_nadir_above",
    "assert_rocof_below",
    "assert_energy_yield",
    "assert_stable",
]


@dataclass(frozen=True)
class Check:
    """The outcome of one requirement: ``bool(check)`` is whether it holds.

    Parameters
    ----------
    ok : bool
        Whether the requirement holds.
    message : str
        What was measured, against which limit, by how much it fails and when.
    value : float
        The measured value (the unit of the check).
    limit : float
        The limit, in the same unit.
    t : float, optional
        When it failed, or the worst instant [s].
    details : dict
        Further results (``check_stable``: the ``analysis``).
    """

    ok: bool
    message: str
    value: float
    limit: float
    t: float | None = None  # [s] when it failed (or the worst instant)
    details: dict[str, Any] = field(default_factory=dict)

    def __bool__(self) -> bool:
        return self.ok

    def require(self) -> Check:
        """Raise ``AssertionError(message)`` unless the requirement holds.

        Returns
        -------
        Check
            The check itself, when it holds.

        Raises
        ------
        AssertionError
            If it does not hold, with its message.
        """
        if not self.ok:
            raise AssertionError(self.message)
        return self


def _tf(res, signal: str = "f") -> tuple[np.ndarray, np.ndarray]:
    """(t [s], f [Hz]) from a Result (``f`` in pu) or a pair of arrays in Hz."""
    if isinstance(res, tuple):
        t, f = (np.asarray(a, float) for a in res)
        return t, f
    return np.asarray(res.t, float), np.asarray(res[signal], float) * F_NOMINAL_HZ


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [i, j] of consecutive True samples."""
    out, i, n = [], 0, mask.size
    while i < n:
        if mask[i]:
            j = i
            while j + 1 < n and mask[j + 1]:
                j += 1
            out.append((i, j))
            i = j + 1
        else:
            i += 1
    return out


# ------------------------------------------------------------------------------ frequency
def check_frequency_in_band(res, lo_Hz: float = 49.9, hi_Hz: float = 50.1,
                            share: float = 0.95) -> Check:
    """Whether the frequency stays inside a band for at least a share of the time.

    The message names the shortfall in time and the longest excursion (start, end, worst
    value and its time).

    Parameters
    ----------
    res : Result or tuple of array_like
        A :class:`~wtcontrol.simulation.Result` (its frequency ``f`` [pu]) or a pair
        ``(t [s], f [Hz])``.
    lo_Hz : float
        The band's lower limit [Hz].
    hi_Hz : float
        The band's upper limit [Hz].
    share : float
        The least share of the time inside (0-1).

    Returns
    -------
    Check
        ``value`` the share inside (0-1), ``limit`` ``share``, ``t`` the worst instant of the
        longest excursion.

    Raises
    ------
    ValueError
        If ``share`` is not in [0, 1] or ``lo_Hz`` is not below ``hi_Hz``.
    """
    if not (0.0 <= share <= 1.0 and lo_Hz < hi_Hz):
        raise ValueError(f"check_frequency_in_band: share {share!r} must be in [0, 1] and "
                         f"lo_Hz {lo_Hz!r} < hi_Hz {hi_Hz!r}")
    t, f = _tf(res)
    span = float(t[-1] - t[0])
    inside = 1.0 - metrics.fraction_outside_band(t, f, lo_Hz, hi_Hz)
    ok = inside >= share - 1e-12
    band = f"[{lo_Hz:g}, {hi_Hz:g}] Hz"
    msg = (f"frequency inside {band} for {100 * inside:.2f} % of {span:g} s, required "
           f"{100 * share:.2f} %")
    worst_t = None
    out = (f < lo_Hz) | (f > hi_Hz)
    if not ok:
        short = share - inside
        msg += f": short by {100 * short:.2f} points ({short * span:.1f} s)"
    runs = _runs(out)
    if runs:
        i, j = max(runs, key=lambda r: t[r[1]] - t[r[0]])
        seg = f[i:j + 1]
        k = i + int(np.argmax(np.abs(seg - 0.5 * (lo_Hz + hi_Hz))))
        worst_t = float(t[k])
        msg += (f"; longest excursion {t[j] - t[i]:.1f} s from t = {t[i]:.1f} s to "
                f"{t[j]:.1f} s, reaching {f[k]:.3f} Hz at t = {t[k]:.1f} s")
    return Check(ok, msg, inside, share, worst_t)


def check_nadir_above(res, limit_Hz: float) -> Check:
    """Whether the lowest frequency stays at or above a limit.

    The message gives the nadir, its time and how long the frequency was below the limit.

    Parameters
    ----------
    res : Result or tuple of array_like
        A :class:`~wtcontrol.simulation.Result` (its frequency ``f`` [pu]) or a pair
        ``(t [s], f [Hz])``.
    limit_Hz : float
        The limit [Hz].

    Returns
    -------
    Check
        ``value`` the nadir [Hz], ``t`` its time [s].

    Examples
    --------
    >>> import numpy as np
    >>> from wtcontrol.testing import check_nadir_above
    >>> t = np.linspace(0.0, 10.0, 101)
    >>> c = check_nadir_above((t, 50.0 - 0.3 * np.sin(t)), 49.5)
    >>> bool(c), round(c.value, 2)
    (True, 49.7)
    """
    t, f = _tf(res)
    fmin, tmin = metrics.nadir(t, f)
    ok = fmin >= limit_Hz
    msg = f"frequency nadir {fmin:.3f} Hz at t = {tmin:.2f} s, limit {limit_Hz:g} Hz"
    if not ok:
        below = metrics.time_outside_band(t, f, limit_Hz, math.inf)
        first = float(t[np.flatnonzero(f < limit_Hz)[0]])
        msg += (f": {limit_Hz - fmin:.3f} Hz below it, first at t = {first:.2f} s, for "
                f"{below:.2f} s in all")
    return Check(ok, msg, fmin, limit_Hz, tmin)


def check_rocof_below(res, limit_Hz_per_s: float, window: float = 0.5) -> Check:
    """Whether the largest rate of change of frequency stays at or below a limit.

    The rate is the least-squares slope over a sliding window
    (:func:`wtcontrol.analysis.metrics.rocof_max`).

    Parameters
    ----------
    res : Result or tuple of array_like
        A :class:`~wtcontrol.simulation.Result` (its frequency ``f`` [pu]) or a pair
        ``(t [s], f [Hz])``.
    limit_Hz_per_s : float
        The limit [Hz/s].
    window : float
        The regression window [s].

    Returns
    -------
    Check
        ``value`` the largest rate [Hz/s], ``t`` the middle of the steepest window [s].
    """
    t, f = _tf(res)
    r = metrics.rocof_max(t, f, window)
    # when: the window with the steepest slope (the same regression, located)
    h = window / 10
    grid = t[0] + h * np.arange(int(math.floor((t[-1] - t[0]) / h * (1 + 1e-12))) + 1)
    y = np.interp(grid, t, f)
    w = (np.arange(11) - 5) * h
    slopes = np.correlate(y, w / np.sum(w * w), mode="valid")
    k = int(np.argmax(np.abs(slopes)))
    t_worst = float(grid[k] + 0.5 * window)
    ok = r <= limit_Hz_per_s
    msg = (f"RoCoF (|df/dt| over {window:g} s windows) peaks at {r:.3f} Hz/s around t = "
           f"{t_worst:.2f} s, limit {limit_Hz_per_s:g} Hz/s")
    if not ok:
        msg += f": {r - limit_Hz_per_s:.3f} Hz/s ({100 * (r / limit_Hz_per_s - 1):.0f} %) over"
    return Check(ok, msg, r, limit_Hz_per_s, t_worst)


# ------------------------------------------------------------------------------ energy
def check_energy_yield(res, reference, at_least: float, signal: str = "P_g") -> Check:
    """Whether a run's energy is at least a share of a reference run's.

    Parameters
    ----------
    res : Result
        The run.
    reference : Result
        The reference run (e.g. the same wind under MPPT at 0°: Tables 6.2, 6.3), over the
        same time span.
    at_least : float
        The least share of the reference's energy (0-1).
    signal : str
        The power signal integrated (default the turbine/farm power ``P_g``).

    Returns
    -------
    Check
        ``value`` the energy yield (0-1); the message in MWh where the result carries its
        power base, else in pu s.
    """
    y = metrics.energy_yield(res.t, res[signal], reference.t, reference[signal])
    ok = y >= at_least - 1e-12
    e, e_ref = metrics.energy(res.t, res[signal]), metrics.energy(reference.t, reference[signal])
    base = res.meta.get("base_MVA") if hasattr(res, "meta") else None
    unit = "pu s"
    if base:
        e, e_ref, unit = e * base / 3600, e_ref * base / 3600, "MWh"
    msg = (f"energy {e:.4g} {unit} is {100 * y:.2f} % of the reference's {e_ref:.4g} {unit}, "
           f"required {100 * at_least:.2f} %")
    if not ok:
        msg += (f": short by {100 * (at_least - y):.2f} points "
                f"({(at_least - y) * e_ref:.3g} {unit}) over {res.t[-1] - res.t[0]:g} s")
    return Check(ok, msg, y, at_least)


# ------------------------------------------------------------------------------ stability
def check_stable(asm_or_opp, inputs: Mapping[str, float] | None = None, *,
                 gm: float = 2.0, pm_deg: float = 30.0, loops: Iterable[str] | None = None,
                 params: Mapping[str, Any] | None = None) -> Check:
    """Whether the closed loop at an operating point is stable, with the loops' margins.

    Every active loop (default :func:`wtcontrol.analysis.linear.standard_loops`; or the names
    in ``loops``) must have a gain margin of at least ``gm`` and a phase margin of at least
    ``pm_deg``.  The message names each failing loop, its margin, the shortfall and the
    crossover frequency, and the unstable eigenvalues if any.

    Parameters
    ----------
    asm_or_opp : OperatingPoint or Assembly
        An :class:`~wtcontrol.analysis.linear.OperatingPoint`, or an assembled system whose
        operating point is found from ``inputs`` (and ``params``).
    inputs : mapping of str to float, optional
        The constant inputs of the operating point (with an Assembly).
    gm : float
        The least gain margin [-].
    pm_deg : float
        The least phase margin [deg].
    loops : iterable of str, optional
        The loops checked (default every loop of the analysis).
    params : mapping, optional
        Parameter overrides (with an Assembly).

    Returns
    -------
    Check
        ``value`` the worst margin relative to its limit (>= 1 passes), ``details``
        ``{"analysis": ...}`` the point's analysis.

    Raises
    ------
    ValueError
        If ``loops`` names a loop the analysis does not have.
    """
    from .analysis.linear import OperatingPoint, analyse_point, operating_point

    opp = asm_or_opp if isinstance(asm_or_opp, OperatingPoint) else operating_point(
        asm_or_opp, dict(inputs or {}), params)
    pa = analyse_point(opp)
    bad = [m for m in pa.modes if not m.neutral and m.eig.real >= 0]
    fails = []
    worst = math.inf
    names = list(pa.margins) if loops is None else list(loops)
    unknown = [n for n in names if n not in pa.margins]
    if unknown:
        raise ValueError(f"check_stable: unknown loop(s) {unknown}; loops: {list(pa.margins)}")
    for n in names:
        mg = pa.margins[n]
        if mg is None:
            continue
        if mg.gm < gm:
            fails.append(f"loop {n!r} gain margin {mg.gm:.3g} < {gm:g} (short by "
                         f"{gm - mg.gm:.3g}) at {mg.w_pc:.3g} rad/s")
        if not math.isnan(mg.pm) and mg.pm < pm_deg:
            fails.append(f"loop {n!r} phase margin {mg.pm:.1f} deg < {pm_deg:g} deg (short by "
                         f"{pm_deg - mg.pm:.1f} deg) at {mg.w_gc:.3g} rad/s")
        worst = min(worst, mg.gm / gm if gm > 0 else math.inf,
                    mg.pm / pm_deg if pm_deg > 0 and not math.isnan(mg.pm) else math.inf)
    if bad:
        fails.insert(0, "unstable eigenvalue(s) " + ", ".join(
            f"{m.eig.real:.3g}{m.eig.imag:+.3g}j" for m in bad))
    where = opp.label()
    ok = not fails
    msg = (f"{where}: stable, margins >= gm {gm:g}, pm {pm_deg:g} deg on {names}" if ok
           else f"{where}: " + "; ".join(fails))
    return Check(ok, msg, worst, 1.0, None, {"analysis": pa})


# ------------------------------------------------------------------------------ asserts
def _section(doc: str, name: str) -> list[str]:
    """The lines of a numpydoc section of a docstring, its header included."""
    lines = inspect.cleandoc(doc).splitlines()
    start = lines.index(name)
    end = next((k for k in range(start + 2, len(lines) - 1)
                if not lines[k].strip() and set(lines[k + 2].strip() or "x") == {"-"}),
               len(lines))
    return lines[start:end]


def _asserting(check):
    """The ``assert_*`` of a ``check_*``: the same arguments; the check when it holds, else
    ``AssertionError`` with its message (:meth:`Check.require`)."""

    @functools.wraps(check)
    def assertion(*args, **kwargs) -> Check:
        return check(*args, **kwargs).require()

    summary = inspect.cleandoc(check.__doc__).splitlines()[0]
    what = summary.removeprefix("Whether ").rstrip(".")
    assertion.__name__ = assertion.__qualname__ = "assert_" + check.__name__.removeprefix(
        "check_")
    assertion.__doc__ = "\n".join([
        f"Assert that {what} (:func:`{check.__name__}`).", "",
        *_section(check.__doc__, "Parameters"), "",
        "Returns", "-------", "Check", "    The check, when it holds.", "",
        "Raises", "------", "AssertionError", "    If it does not hold, with the check's message.",
    ]) + "\n"
    return assertion


assert_frequency_in_band = _asserting(check_frequency_in_band)
assert_nadir_above = _asserting(check_nadir_above)
assert_rocof_below = _asserting(check_rocof_below)
assert_energy_yield = _asserting(check_energy_yield)
assert_stable = _asserting(check_stable)
