"""The wind series: checking, the :class:`WindSeries` container, constant and demonstration series.

A series is time [s] and wind speed [m/s] with a name and a ``source`` that says how it was
made.  :func:`check_wind` is the one check every series passes (on construction, and on
reading a file, :mod:`wtcontrol.models.wind.reading`); :func:`demo_series` is the
deterministic series of the thesis's Sec. 5.2 demonstration.

Units: time [s], wind speed [m/s].
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...core.errors import EXIT_INPUT, WtcontrolError

__all__ = [
    "GAP_FACTOR",
    "V_MAX",
    "WindBandError",
    "WindDataError",
    "WindSeries",
    "check_wind",
    "constant_series",
    "demo_series",
]


V_MAX = 60.0
"""Largest accepted wind speed [m/s]; anything above is taken to be a unit or data error."""

GAP_FACTOR = 10.0
"""A time step larger than this many median steps is reported as a gap."""


class WindDataError(WtcontrolError, ValueError):
    """Bad wind data: the message names the file (or ``<array>``), where, and the value."""

    exit_code = EXIT_INPUT


class WindBandError(WindDataError):
    """A synthesised series left the band its kind must stay in (e.g. normal wind above rated)."""


# --------------------------------------------------------------------------------------------
# Checking and the series container
# --------------------------------------------------------------------------------------------


def _check(t: np.ndarray, v: np.ndarray, where: str, labels: Sequence[str] | None) -> None:
    """Validate (t, v); ``labels[i]`` names sample i in messages (e.g. ``"line 7"``)."""

    def at(i: int) -> str:
        return labels[i] if labels is not None else f"sample {i}"

    if t.ndim != 1 or v.ndim != 1:
        raise WindDataError(
            f"{where}: time and wind speed must be 1-D, got shapes {t.shape}, {v.shape}"
        )
    if t.size != v.size:
        raise WindDataError(f"{where}: time has {t.size} samples but wind speed has {v.size}")
    if t.size < 2:
        raise WindDataError(f"{where}: need at least 2 samples, got {t.size}")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        i = int(bad[0])
        raise WindDataError(f"{where}: time is not finite at {at(i)}: {float(t[i])!r}")
    bad = np.flatnonzero(~np.isfinite(v))
    if bad.size:
        i = int(bad[0])
        raise WindDataError(f"{where}: wind speed is not finite at {at(i)}: {float(v[i])!r}")
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0.0)
    if bad.size:
        i = int(bad[0]) + 1
        raise WindDataError(
            f"{where}: time not strictly increasing at {at(i)}: {float(t[i])!r} after "
            f"{float(t[i - 1])!r}"
        )
    med = float(np.median(dt))
    bad = np.flatnonzero(dt > GAP_FACTOR * med)
    if bad.size:
        i = int(bad[0]) + 1
        raise WindDataError(
            f"{where}: gap in time at {at(i)}: step {dt[i - 1]:g} s from t = {t[i - 1]:g} s "
            f"to {t[i]:g} s exceeds {GAP_FACTOR:g} x the median step {med:g} s"
        )
    bad = np.flatnonzero((v < 0.0) | (v > V_MAX))
    if bad.size:
        i = int(bad[0])
        raise WindDataError(
            f"{where}: wind speed outside 0-{V_MAX:g} m/s at {at(i)} (t = {t[i]:g} s): {v[i]:g}"
        )


def check_wind(t: np.ndarray, v: np.ndarray, where: str = "<array>") -> None:
    """Raise :class:`WindDataError` unless (t, v) is a usable wind series.

    Rejected: fewer than 2 samples; t and v of different length; NaN/inf; time not strictly
    increasing; a gap (a step larger than 10 x the median step); speed outside 0-60 m/s.
    Messages name ``where`` (a file path or ``"<array>"``), the sample index and the value.

    Parameters
    ----------
    t : array_like
        Times [s].
    v : array_like
        Wind speeds [m/s].
    where : str, optional
        What the series is (a file path), for the message.

    Raises
    ------
    WindDataError
        If the series is not usable (see above).
    """
    _check(np.asarray(t, dtype=float), np.asarray(v, dtype=float), where, None)


@dataclass(frozen=True)
class WindSeries:
    """A wind speed series: time ``t`` [s], speed ``v`` [m/s], a ``name`` and its ``source``.

    ``source`` says how it was made: a file path, or generator, seed and parameters.  Arrays are
    stored read-only as float64; validated by :func:`check_wind` on construction.

    Parameters
    ----------
    t : array_like
        Times [s], strictly increasing.
    v : array_like
        Wind speeds [m/s], 0-:data:`V_MAX`.
    name : str
        Name of the series.
    source : str
        How it was made.

    Raises
    ------
    WindDataError
        If (t, v) fails :func:`check_wind`.
    """

    t: np.ndarray
    v: np.ndarray
    name: str
    source: str

    def __post_init__(self) -> None:
        t = np.array(self.t, dtype=float)
        v = np.array(self.v, dtype=float)
        check_wind(t, v, where=f"WindSeries {self.name!r} ({self.source})")
        t.setflags(write=False)
        v.setflags(write=False)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "v", v)

    def __len__(self) -> int:
        return int(self.t.size)

    @property
    def dt(self) -> float | None:
        """Sample time [s] if the series is uniformly sampled (to 1e-6 relative), else None."""
        d = np.diff(self.t)
        step = float(np.median(d))
        if np.all(np.abs(d - step) <= 1e-6 * step):
            return step
        return None

    @property
    def duration(self) -> float:
        """Length of the series t[-1] - t[0] [s]."""
        return float(self.t[-1] - self.t[0])

    @property
    def mean(self) -> float:
        """Sample mean [m/s]."""
        return float(np.mean(self.v))

    @property
    def std(self) -> float:
        """Sample standard deviation (ddof = 0) [m/s]."""
        return float(np.std(self.v))

    def at(self, t: float | np.ndarray) -> float | np.ndarray:
        """Wind speed [m/s] at time(s) ``t`` [s], linear interpolation, held at the ends.

        Parameters
        ----------
        t : float or numpy.ndarray
            Time(s) [s].

        Returns
        -------
        float or numpy.ndarray
            Wind speed(s) [m/s], the shape of ``t``.
        """
        return np.interp(t, self.t, self.v)

    def window(self, t0: float, t1: float) -> WindSeries:
        """The samples with t0 <= t <= t1 (times unchanged).

        Parameters
        ----------
        t0 : float
            First time kept [s].
        t1 : float
            Last time kept [s].

        Returns
        -------
        WindSeries
            The window, its ``source`` noting it.

        Raises
        ------
        WindDataError
            If fewer than 2 samples fall in the window.
        """
        keep = (self.t >= t0) & (self.t <= t1)
        return WindSeries(
            self.t[keep], self.v[keep], self.name, f"{self.source}; window [{t0:g}, {t1:g}] s"
        )

    def shifted(self, to_zero: bool = True, offset: float = 0.0) -> WindSeries:
        """Times moved so the series starts at 0 (``to_zero``), then by ``offset`` [s].

        Parameters
        ----------
        to_zero : bool, optional
            Move the first sample to t = 0 first.
        offset : float, optional
            Shift added to the times [s].

        Returns
        -------
        WindSeries
            The same speeds at the moved times.
        """
        t = self.t - (self.t[0] if to_zero else 0.0) + offset
        return WindSeries(t, self.v, self.name, self.source)

    def scaled(self, mean: float) -> WindSeries:
        """Speeds multiplied so the mean becomes ``mean`` [m/s] (turbulence intensity kept).

        Parameters
        ----------
        mean : float
            The new mean wind speed [m/s].

        Returns
        -------
        WindSeries
            The scaled series, its ``source`` noting the factor.

        Raises
        ------
        WindDataError
            If a scaled speed leaves 0-:data:`V_MAX`.
        """
        k = mean / self.mean
        return WindSeries(self.t, self.v * k, self.name, f"{self.source}; scaled x{k:.6g}")

    def to_csv(self, path: str | os.PathLike[str], comment: str | None = None) -> Path:
        """Write ``time_s,wind_ms`` CSV (6 decimals) atomically; returns the path.

        The file starts with ``# <name>: <source>`` (and ``# <comment>``), then the header.
        Written to a temporary file in the same directory and moved into place with
        :func:`os.replace`, so a reader never sees a half-written file.

        Parameters
        ----------
        path : str or os.PathLike
            The file to write.
        comment : str or None, optional
            More comment lines, one ``#`` line each.

        Returns
        -------
        pathlib.Path
            ``path``.
        """
        path = Path(path)
        lines = [f"# {self.name}: {self.source}"]
        if comment:
            lines += [f"# {c}" for c in comment.splitlines()]
        lines.append("time_s,wind_ms")
        body = "\n".join(f"{ti:.6f},{vi:.6f}" for ti, vi in zip(self.t, self.v, strict=True))
        text = "\n".join(lines) + "\n" + body + "\n"
        from ...runtime.files import write_text_atomic

        write_text_atomic(path, text)
        return path


def constant_series(v: float, duration: float, dt: float = 1.0, name: str = "") -> WindSeries:
    """Constant wind ``v`` [m/s] from 0 to ``duration`` [s] (e.g. 9.6 m/s, Sec. 7.2.1).

    Parameters
    ----------
    v : float
        Wind speed [m/s].
    duration : float
        Length [s].
    dt : float, optional
        Sample time [s].
    name : str, optional
        Name; empty: ``"constant <v> m/s"``.

    Returns
    -------
    WindSeries
        The series: round(duration/dt) + 1 samples from t = 0.
    """
    n = int(round(duration / dt)) + 1
    t = np.arange(n) * dt
    return WindSeries(t, np.full(n, float(v)), name or f"constant {v:g} m/s", "constant_series")


# --------------------------------------------------------------------------------------------
# Sec. 5.2 demonstration series
# --------------------------------------------------------------------------------------------


def _demo_knots() -> list[tuple[float, float]]:
    """(time [s], speed [m/s]) knots of the Sec. 5.2 demonstration series.

    Consecutive knots with the same speed are plateaus; others are joined by half-cosine
    ramps (continuous slope).
    """
    knots = [
        (0.0, 13.0),
        (60.0, 13.0),  # above rated: pitching, rated power
        (150.0, 7.5),  # wind drops, rotor leaves rated speed
        (180.0, 7.5),
        (250.0, 10.0),  # through ~9 m/s near 220 s: rated speed again at P ~ 0.5 pu
        (290.0, 11.0),
        (365.0, 11.0),
        (375.0, 12.0),  # the 11 -> 12 m/s rise near 370 s (pitch deflection, Sec. 5.2)
        (470.0, 12.0),
    ]
    for k in range(9):  # staircase 12 -> 3 m/s: 30-s ramp, 40-s plateau per 1 m/s
        t_ramp_end = 470.0 + 70.0 * k + 30.0
        v = 12.0 - (k + 1)
        knots += [(t_ramp_end, v), (t_ramp_end + 40.0, v)]
    knots += [(1140.0, 1.5), (1200.0, 1.5)]  # below cut-in 2 m/s: shut-down before 1200 s
    return knots


def demo_series(dt: float = 1.0) -> WindSeries:
    """The Sec. 5.2 / Fig. 5.2 demonstration series: above rated down through cut-in, 1200 s.

    Deterministic, built from plateaus joined by half-cosine ramps (knots in the source):
    13 m/s to 60 s (above rated 12 m/s); down to 7.5 m/s at 150 s; back up through ~9 m/s
    near 220 s (the thesis: rated speed reached at ~220 s with P_g ~ 0.5 pu) to 11 m/s at
    290 s; 11 -> 12 m/s between 365 and 375 s (the thesis's pitch deflection at ~370 s);
    12 m/s to 470 s; then a staircase of 1 m/s steps every 70 s down to 3 m/s at 1100 s
    (low power, minimum rotor speed near 1000 s); 1.5 m/s from 1140 s, below cut-in 2 m/s,
    where the turbine shuts down before 1200 s.  The thesis's own series is not published.

    Parameters
    ----------
    dt : float
        Sample time [s].

    Returns
    -------
    WindSeries
        Time [s] from 0 to 1200 s and wind speed [m/s].

    Examples
    --------
    >>> import wtcontrol as wt
    >>> wind = wt.demo_series()
    >>> wind.duration, float(wind.v[0]), float(wind.v[-1])
    (1200.0, 13.0, 1.5)
    """
    knots = _demo_knots()
    n = int(round(1200.0 / dt)) + 1
    t = np.arange(n) * dt
    v = np.empty(n)
    kt = np.array([k[0] for k in knots])
    kv = np.array([k[1] for k in knots])
    seg = np.clip(np.searchsorted(kt, t, side="right") - 1, 0, len(kt) - 2)
    t0, t1 = kt[seg], kt[seg + 1]
    v0, v1 = kv[seg], kv[seg + 1]
    x = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
    v[:] = v0 + (v1 - v0) * 0.5 * (1.0 - np.cos(np.pi * x))
    knot_text = " ".join(f"({a:g},{b:g})" for a, b in knots)
    return WindSeries(
        t, v, "demo_sec5_2", f"wtcontrol.models.wind.demo_series(dt={dt:g}); knots {knot_text}"
    )
