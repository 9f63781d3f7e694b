"""Wind speed series: load, check, synthesise (IEC 61400-1 Kaimal), filter.

The thesis drives every study with measured 1-s wind series (Sec. 3.9): a "normal" and an
"extreme" series, both processed to represent (i) the wind averaged over one rotor and (ii) the
wind averaged over the whole farm.  The measurements are private, so this module substitutes
seeded synthetic series built the same way:

    point wind at hub (Kaimal, IEC 61400-1 ed. 3, NTM or ETM turbulence)
      -> rotor-averaging filter      (Sorensen, Hansen & Carlos Rosas 2002, rotor admittance)
      -> farm-aggregation filter     (same paper's coherence model; skipped with ``farm=False``)

Single-point Kaimal synthesis is a few lines of random-phase spectral synthesis, written here by
hand rather than taken from a library (pyconturb, TurbSim wrappers): those simulate 3-D fields
with coherence and would bring a large dependency for one column of numbers.

Reference series (shipped under ``wtcontrol/data``, 600 s at 1 s, regenerated exactly from the
seeds in :data:`REFERENCE` by ``python -m wtcontrol.wind regenerate``; stats over 600 s):

``wind_normal.csv`` (seed 40; mean 8.30, std 1.14, min 5.91, max 10.30 m/s)
    NTM, class A (I_ref = 0.16), mean parameter 8.5 m/s, rotor- and farm-filtered; stays inside
    4-12 m/s (below rated wind, Sec. 6.4.1).  Chapter 6 normal wind.
``wind_extreme.csv`` (seed 145; mean 10.64, std 2.00, min 7.50, max 16.51 m/s)
    ETM (c = 2 m/s, V_ave = 10 m/s, class I), class A, mean parameter 10.25 m/s, rotor- and
    farm-filtered; higher and swinging more, above rated at times (Sec. 6.4.2).
``wind_normal_turbine.csv`` (seed 40; mean 8.18, std 1.53, min 4.26, max 11.06 m/s)
    The normal series' realisation without the farm filter (Sec. 7.2.3 uses the normal series
    "not filtered according to the aggregated wind farm model").

Seeds were chosen by :func:`select_seed` (normal among 0-49, extreme among 100-149, so the two
kinds do not share random phases) by a stated criterion: the thesis's normal series shows
gust-then-drop events (power peaks near 160/180 and 280 s, dips near 190 and 290 s,
Sec. 6.3.1), so the criterion rewards the two largest separated 30-s drops among seeds that
stay inside the band with margin.  No attempt is made to match the private data themselves.

Parameters not in the thesis are marked "chosen" where they are defined: the rotor filter's
zero constant b (fitted), the farm's coherence decay factor and turbine spacing.

Units: time [s], wind speed [m/s], frequency [Hz], lengths [m].
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
from scipy import integrate, optimize, signal

__all__ = [
    "REFERENCE",
    "V_MAX",
    "WindBandError",
    "WindDataError",
    "WindSeries",
    "check_wind",
    "constant_series",
    "demo_series",
    "etm_sigma",
    "farm_admittance_exact",
    "farm_average",
    "farm_filter_tf",
    "kaimal_length_scale",
    "kaimal_psd",
    "kaimal_series",
    "ntm_sigma",
    "read_wind_csv",
    "reference_series",
    "regenerate_reference",
    "rotor_admittance_exact",
    "rotor_average",
    "rotor_filter_tf",
    "select_seed",
    "synthesise",
]

V_MAX = 60.0
"""Largest accepted wind speed [m/s]; anything above is taken to be a unit or data error."""

GAP_FACTOR = 10.0
"""A time step larger than this many median steps is reported as a gap."""


class WindDataError(ValueError):
    """Bad wind data: the message names the file (or ``<array>``), where, and the value."""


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
    """Raise :class:`WindDataError` unless (t [s], v [m/s]) is a usable wind series.

    Rejected: fewer than 2 samples; t and v of different length; NaN/inf; time not strictly
    increasing; a gap (a step larger than 10 x the median step); speed outside 0-60 m/s.
    Messages name ``where`` (a file path or ``"<array>"``), the sample index and the value.
    """
    _check(np.asarray(t, dtype=float), np.asarray(v, dtype=float), where, None)


@dataclass(frozen=True)
class WindSeries:
    """A wind speed series: time ``t`` [s], speed ``v`` [m/s], a ``name`` and its ``source``.

    ``source`` says how it was made: a file path, or generator, seed and parameters.  Arrays are
    stored read-only as float64; validated by :func:`check_wind` on construction.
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
        """t[-1] - t[0] [s]."""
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
        """Wind speed [m/s] at time(s) ``t`` [s], linear interpolation, held at the ends."""
        return np.interp(t, self.t, self.v)

    def window(self, t0: float, t1: float) -> WindSeries:
        """The samples with t0 <= t <= t1 (times unchanged)."""
        keep = (self.t >= t0) & (self.t <= t1)
        return WindSeries(
            self.t[keep], self.v[keep], self.name, f"{self.source}; window [{t0:g}, {t1:g}] s"
        )

    def shifted(self, to_zero: bool = True, offset: float = 0.0) -> WindSeries:
        """Times moved so the series starts at 0 (``to_zero``), then by ``offset`` [s]."""
        t = self.t - (self.t[0] if to_zero else 0.0) + offset
        return WindSeries(t, self.v, self.name, self.source)

    def scaled(self, mean: float) -> WindSeries:
        """Speeds multiplied so the mean becomes ``mean`` [m/s] (turbulence intensity kept)."""
        k = mean / self.mean
        return WindSeries(self.t, self.v * k, self.name, f"{self.source}; scaled x{k:.6g}")

    def to_csv(self, path: str | os.PathLike[str], comment: str | None = None) -> Path:
        """Write ``time_s,wind_ms`` CSV (6 decimals) atomically; returns the path.

        The file starts with ``# <name>: <source>`` (and ``# <comment>``), then the header.
        Written to a temporary file in the same directory and moved into place with
        :func:`os.replace`, so a reader never sees a half-written file.
        """
        path = Path(path)
        lines = [f"# {self.name}: {self.source}"]
        if comment:
            lines += [f"# {c}" for c in comment.splitlines()]
        lines.append("time_s,wind_ms")
        body = "\n".join(f"{ti:.6f},{vi:.6f}" for ti, vi in zip(self.t, self.v, strict=True))
        text = "\n".join(lines) + "\n" + body + "\n"
        from .io import write_text_atomic

        write_text_atomic(path, text)
        return path


def constant_series(v: float, duration: float, dt: float = 1.0, name: str = "") -> WindSeries:
    """Constant wind ``v`` [m/s] from 0 to ``duration`` [s] (e.g. 9.6 m/s, Sec. 7.2.1)."""
    n = int(round(duration / dt)) + 1
    t = np.arange(n) * dt
    return WindSeries(t, np.full(n, float(v)), name or f"constant {v:g} m/s", "constant_series")


# --------------------------------------------------------------------------------------------
# CSV
# --------------------------------------------------------------------------------------------


def _floats(cells: list[str]) -> list[float] | None:
    try:
        return [float(c) for c in cells]
    except ValueError:
        return None


def read_wind_csv(path: str | os.PathLike[str], name: str | None = None) -> WindSeries:
    """Read a wind series from CSV: time [s], wind speed [m/s].

    Format: comma-separated; blank lines and lines starting with ``#`` are skipped; the first
    other line may be a header.  A header that names the time column (``time_s``, ``time``,
    ``t``) and the wind column (``wind_ms``, ``wind``, ``v``, ``speed``, ...) is followed, in
    any column order and with any number of other columns; without names two columns are
    taken as (time, speed), and columns that look swapped are an error saying so.  Every
    failure raises :class:`WindDataError` naming the file and the line number (1-based, as an
    editor shows it) and the offending value: missing file, empty file, a row that is not the
    expected numeric columns, and everything :func:`check_wind` rejects.
    """
    path = Path(path)
    where = str(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise WindDataError(f"{where}: wind file not found") from None
    except IsADirectoryError:
        raise WindDataError(f"{where}: is a directory, not a wind file") from None
    except UnicodeDecodeError as exc:
        raise WindDataError(f"{where}: not a text file ({exc.reason})") from None

    t_list: list[float] = []
    v_list: list[float] = []
    labels: list[str] = []
    cols: tuple[int, int] = (0, 1)
    ncol = 2
    seen_first = False
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        cells = [c.strip() for c in line.split(",")]
        values = _floats(cells)
        if not seen_first:
            seen_first = True
            if values is None:  # header: columns are taken by name where it names them
                named = _header_columns(cells)
                if named is not None:
                    cols, ncol = named, len(cells)
                    continue
                if len(cells) == 2:
                    continue
                raise WindDataError(
                    f"{where}: line {lineno}: header {line!r} has {len(cells)} columns; more "
                    "than two columns need the names 'time_s' and 'wind_ms'"
                )
        if values is None or len(values) != ncol:
            what = "two numeric columns" if ncol == 2 else f"{ncol} numeric columns"
            raise WindDataError(
                f"{where}: line {lineno}: expected {what} (time, speed), got {line!r}"
            )
        t_list.append(values[cols[0]])
        v_list.append(values[cols[1]])
        labels.append(f"line {lineno}")
    if not t_list:
        raise WindDataError(f"{where}: no data rows (empty file or only header/comments)")
    t = np.asarray(t_list)
    v = np.asarray(v_list)
    if t.size > 2 and np.any(np.diff(t) <= 0) and np.all(np.diff(v) > 0):
        raise WindDataError(
            f"{where}: the columns look swapped: the first column must be time [s] and the "
            "second wind speed [m/s] (or name them in a header line: time_s,wind_ms)")
    _check(t, v, where, labels)
    return WindSeries(t, v, name or path.stem, where)


#: header names recognised for the two columns of a wind file (lower case)
_TIME_NAMES = ("time_s", "time", "t", "t_s", "time [s]", "seconds")
_WIND_NAMES = ("wind_ms", "wind", "v", "v_ms", "speed", "wind_speed", "wind speed [m/s]",
               "u", "ws")


def _header_columns(cells: list[str]) -> tuple[int, int] | None:
    """(time column, wind column) from header names, or None if the header does not name
    exactly one of each."""
    names = [c.lower() for c in cells]
    ti = [i for i, n in enumerate(names) if n in _TIME_NAMES]
    wi = [i for i, n in enumerate(names) if n in _WIND_NAMES]
    if len(ti) == 1 and len(wi) == 1:
        return ti[0], wi[0]
    return None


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
        t, v, "demo_sec5_2", f"wtcontrol.wind.demo_series(dt={dt:g}); knots {knot_text}"
    )


# --------------------------------------------------------------------------------------------
# IEC 61400-1 ed. 3 turbulence and the Kaimal spectrum
# --------------------------------------------------------------------------------------------


def ntm_sigma(v_hub: float, i_ref: float) -> float:
    """Normal turbulence model: sigma_1 = I_ref (0.75 V_hub + 5.6) [m/s] (IEC 61400-1 ed. 3)."""
    return i_ref * (0.75 * v_hub + 5.6)


def etm_sigma(v_hub: float, i_ref: float, v_ave: float, c: float = 2.0) -> float:
    """Extreme turbulence model [m/s] (IEC 61400-1 ed. 3, 6.3.2.3).

    sigma_1 = c I_ref (0.072 (V_ave/c + 3)(V_hub/c - 4) + 10), c = 2 m/s; V_ave is the annual
    mean at hub height (0.2 V_ref: 10 m/s for class I).
    """
    return c * i_ref * (0.072 * (v_ave / c + 3.0) * (v_hub / c - 4.0) + 10.0)


def kaimal_length_scale(hub_height: float) -> float:
    """Longitudinal Kaimal integral scale L_u = 8.1 Lambda_1 [m].

    Lambda_1 = 0.7 z for z <= 60 m, 42 m above (IEC 61400-1 ed. 3).
    """
    lam1 = 0.7 * hub_height if hub_height <= 60.0 else 42.0
    return 8.1 * lam1


def kaimal_psd(f: np.ndarray, sigma: float, v_hub: float, length_scale: float) -> np.ndarray:
    """One-sided Kaimal spectrum S(f) = sigma^2 (4L/V) / (1 + 6 f L/V)^(5/3) [m^2/s^2/Hz]."""
    f = np.asarray(f, dtype=float)
    lv = length_scale / v_hub
    return sigma**2 * 4.0 * lv / (1.0 + 6.0 * f * lv) ** (5.0 / 3.0)


def kaimal_series(
    v_mean: float,
    sigma: float,
    duration: float,
    dt: float,
    seed: int,
    hub_height: float = 80.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Point longitudinal turbulence u(t) [m/s] (zero mean) with a Kaimal spectrum.

    Random-phase spectral synthesis: n = round(duration/dt) + 1 samples, Fourier lines
    f_k = k/(n dt) for k = 1 .. n//2 (the Nyquist line is dropped for even n, the mean is 0),
    amplitudes sqrt(2 S(f_k) df) scaled so that sum(a_k^2)/2 = sigma^2, and phases uniform on
    [0, 2 pi) from ``numpy.random.default_rng(seed)``; u = irfft.  The sample variance over
    the full record is then sigma^2 exactly (not only in expectation).  The same seed with a
    different duration or dt gives a different series.  Returns (t from 0, u).
    """
    if duration <= 0 or dt <= 0:
        raise ValueError(f"duration and dt must be positive, got {duration}, {dt}")
    if sigma < 0:
        raise ValueError(f"sigma must be >= 0, got {sigma}")
    n = int(round(duration / dt)) + 1
    if n < 4:
        raise ValueError(f"need at least 4 samples, got {n} (duration {duration}, dt {dt})")
    df = 1.0 / (n * dt)
    k = np.arange(1, n // 2 + 1)
    if n % 2 == 0:
        k = k[:-1]  # drop the Nyquist line: its phase cannot be random
    f = k * df
    amp = np.sqrt(2.0 * kaimal_psd(f, 1.0, v_mean, kaimal_length_scale(hub_height)) * df)
    amp *= sigma / math.sqrt(0.5 * float(np.sum(amp**2)))
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, 2.0 * np.pi, size=k.size)
    spec = np.zeros(n // 2 + 1, dtype=complex)
    spec[k] = 0.5 * n * amp * np.exp(1j * phase)
    u = np.fft.irfft(spec, n=n)
    return np.arange(n) * dt, u


# --------------------------------------------------------------------------------------------
# Sorensen et al. (2002) rotor and farm filters
# --------------------------------------------------------------------------------------------

ROTOR_GAMMA = 1.3
"""Rotor filter time-scale factor gamma [-]: tau = gamma R / V (Sorensen et al. 2002)."""
ROTOR_A = 0.55
"""Rotor filter shape constant a [-] (Sorensen et al. 2002)."""
ROTOR_B = 1.3
"""Rotor filter zero constant b [-]: chosen by least-squares fit to the exact admittance."""


def rotor_filter_tf(radius_m: float, v_mean: float) -> tuple[np.ndarray, np.ndarray]:
    """Rotor-averaging filter (num, den) in s, mapping point wind to rotor-effective wind.

    ::

        point v --> [ (sqrt2 + b tau s) / ((sqrt2 + a tau s)(1 + b tau s / sqrt a)) ] --> v_rotor
                    tau = gamma R / V,  gamma = 1.3, a = 0.55, b = 1.3

    The rational approximation of the 0th-harmonic rotor admittance used in the
    Sorensen, Hansen & Carlos Rosas (2002) wind model (with gamma and a as commonly quoted
    for it).  We could not check the published equation against a copy of the paper, so the
    form is verified here instead: DC gain 1 (the mean wind passes unchanged), and at high
    frequency |H| -> 1/(sqrt(a) tau omega), which is exactly the asymptote of the disc-averaged
    admittance :func:`rotor_admittance_exact` for a Davenport coherence exp(-A f d / V) with
    A = 2 sqrt(2) pi gamma sqrt(a) ~ 8.57.  With b = 1.3 (our least-squares fit; b does not
    move the asymptotes) |H| stays within ~5 % of that exact admittance from f R/V = 1e-3 to
    1e2.  Units: R [m], V [m/s], s [rad/s].
    """
    if radius_m <= 0 or v_mean <= 0:
        raise ValueError(f"radius_m and v_mean must be positive, got {radius_m}, {v_mean}")
    tau = ROTOR_GAMMA * radius_m / v_mean
    a, b, r2 = ROTOR_A, ROTOR_B, math.sqrt(2.0)
    num = np.array([b * tau, r2])
    den = np.polymul([a * tau, r2], [b * tau / math.sqrt(a), 1.0])
    return num, den


def rotor_coherence_decay() -> float:
    """Davenport decay factor A [-] whose disc admittance the rotor filter reproduces."""
    return 2.0 * math.sqrt(2.0) * math.pi * ROTOR_GAMMA * math.sqrt(ROTOR_A)


def _disc_distance_pdf(d: np.ndarray, radius: float) -> np.ndarray:
    """PDF of the distance between two uniform random points in a disc of radius R."""
    u = np.clip(d / (2.0 * radius), 0.0, 1.0)
    return d / radius**2 * (4.0 / np.pi) * (np.arccos(u) - u * np.sqrt(1.0 - u * u))


def rotor_admittance_exact(
    f: np.ndarray, radius_m: float, v_mean: float, decay: float | None = None
) -> np.ndarray:
    """|F_0(f)| of the rotor-averaged wind for coherence exp(-A f d / V) over the disc.

    |F_0|^2 = (1/A_rot^2) double-integral coh(f, |r1 - r2|) dA1 dA2, computed through the
    distance distribution of two points in a disc.  ``decay`` defaults to
    :func:`rotor_coherence_decay`.  For checking :func:`rotor_filter_tf`.
    """
    a_dec = rotor_coherence_decay() if decay is None else decay
    out = []
    for fi in np.atleast_1d(np.asarray(f, dtype=float)):
        k = a_dec * fi / v_mean
        # beyond d = 40/k the integrand is below e^-40 of its scale: cut there so that quad
        # resolves the narrow peak near d = 0 at high frequency
        d_max = 2.0 * radius_m if k * 2.0 * radius_m <= 40.0 else 40.0 / k
        val, _ = integrate.quad(
            lambda d, k=k: _disc_distance_pdf(d, radius_m) * math.exp(-k * d),
            0.0,
            d_max,
            limit=200,
            epsabs=0.0,
            epsrel=1e-10,
        )
        out.append(math.sqrt(val))
    return np.asarray(out)


FARM_DECAY = 1.5
"""Coherence decay factor A [-] between turbines, coherence exp(-A f d / V): chosen.

Not from the thesis, whose farm filtering [21] is not described.  Farm-scale decay factors are
uncertain and the thesis's series were processed to keep large fluctuations (Sec. 6.4.2), so A
was set low enough that the farm-filtered normal series keeps a standard deviation of about
1 m/s over 600 s (the Sec. 6.3 gust-then-drop events survive).  A = 4 gives ~0.75 m/s.
"""
FARM_SPACING = 500.0
"""Default turbine spacing [m] (about 5.4 rotor diameters of R = 46 m): chosen."""


def _farm_layout(n_turbines: int, spacing_m: float) -> np.ndarray:
    """Positions [m] of n turbines on the most nearly square full grid (20 -> 4 x 5)."""
    rows = int(math.isqrt(n_turbines))
    while n_turbines % rows:
        rows -= 1
    cols = n_turbines // rows
    ii, jj = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    return spacing_m * np.column_stack([ii.ravel(), jj.ravel()]).astype(float)


def _farm_distances(n_turbines: int, spacing_m: float) -> np.ndarray:
    xy = _farm_layout(n_turbines, spacing_m)
    return np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1)).ravel()


def farm_admittance_exact(
    f: np.ndarray,
    v_mean: float,
    n_turbines: int = 20,
    spacing_m: float = FARM_SPACING,
    decay: float = FARM_DECAY,
) -> np.ndarray:
    """|F_farm(f)| of the farm-average wind from the coherence model.

    The average of N point winds u_i with coherence coh_ij = exp(-A f d_ij / V) (Davenport
    form, as in Sorensen et al. 2002) has spectrum S_u(f) |F_farm|^2 with
    |F_farm|^2 = (1/N^2) sum_ij coh_ij: 1 at low frequency (fully coherent), 1/N at high
    frequency (independent turbines).  Travel-time phase between rows is neglected (no wind
    direction), which keeps the most fluctuation, in line with the thesis's series chosen for
    large fluctuations (Sec. 6.4.2).
    """
    d = _farm_distances(n_turbines, spacing_m)
    f = np.atleast_1d(np.asarray(f, dtype=float))
    coh = np.exp(-decay * np.outer(f, d) / v_mean)
    return np.sqrt(coh.mean(axis=1))


def _farm_tau(v_mean: float, n_turbines: int, spacing_m: float, decay: float) -> float:
    """Least-squares (log magnitude) fit of the lead-lag time constant to the exact admittance."""
    rn = math.sqrt(n_turbines)
    # dimensionless grid: x = A f s / V spans the whole transition
    x = np.logspace(-3, 2, 200)
    f = x * v_mean / (decay * spacing_m)
    target = np.log(farm_admittance_exact(f, v_mean, n_turbines, spacing_m, decay))
    w = 2.0 * np.pi * f

    def err(log_tau: float) -> float:
        tau = math.exp(log_tau)
        mag2 = (1.0 + (w * tau / rn) ** 2) / (1.0 + (w * tau) ** 2)
        return float(np.sum((0.5 * np.log(mag2) - target) ** 2))

    t_ref = decay * spacing_m / v_mean
    res = optimize.minimize_scalar(
        err, bounds=(math.log(1e-3 * t_ref), math.log(1e3 * t_ref)), method="bounded"
    )
    return math.exp(res.x)


def farm_filter_tf(
    v_mean: float,
    n_turbines: int = 20,
    spacing_m: float = FARM_SPACING,
    decay: float = FARM_DECAY,
) -> tuple[np.ndarray, np.ndarray]:
    """Farm-aggregation filter (num, den) in s: rotor wind of one turbine -> farm-average wind.

    ::

        v_rotor --> [ (1 + tau_f s / sqrt N) / (1 + tau_f s) ] --> v_farm

    Justified by the coherence model of :func:`farm_admittance_exact`: DC gain 1 (the mean and
    slow variations are common to all turbines) and high-frequency gain 1/sqrt(N) (independent
    fluctuations average out).  tau_f is a least-squares fit to the exact admittance and so
    scales as A s / V: it grows with farm extent and falls with mean wind.  For the defaults
    (20 turbines 4 x 5, 500 m, A = 1.5, V = 8.5 m/s) tau_f is 38.7 s, and |H| is within
    10 % of the exact admittance over the whole transition.
    """
    if n_turbines < 1 or spacing_m <= 0 or decay <= 0 or v_mean <= 0:
        raise ValueError("n_turbines >= 1 and positive spacing_m, decay, v_mean required")
    if n_turbines == 1:
        return np.array([1.0]), np.array([1.0])
    tau = _farm_tau(v_mean, n_turbines, spacing_m, decay)
    return np.array([tau / math.sqrt(n_turbines), 1.0]), np.array([tau, 1.0])


def _apply_tf(v: np.ndarray, dt: float, num: np.ndarray, den: np.ndarray) -> np.ndarray:
    """Causal filtering by the Tustin discretisation, started in steady state at v[0]."""
    if len(den) == 1:
        return np.asarray(v, dtype=float) * (num[0] / den[0])
    b, a, _ = signal.cont2discrete((num, den), dt, method="bilinear")
    b = np.ravel(b)
    zi = signal.lfilter_zi(b, a) * v[0]
    y, _ = signal.lfilter(b, a, v, zi=zi)
    return y


def _require_uniform(series: WindSeries) -> float:
    dt = series.dt
    if dt is None:
        raise WindDataError(f"{series.source}: filtering needs a uniformly sampled series")
    return dt


def rotor_average(series: WindSeries, radius_m: float, v_mean: float | None = None) -> WindSeries:
    """Rotor-effective wind from a point (hub) series through :func:`rotor_filter_tf`.

    ``radius_m`` is the rotor radius [m] of one turbine (46.05 m for the thesis's 3 MW
    turbine, DESIGN); ``v_mean`` [m/s] sets the time scale and defaults to the series mean.
    The filter starts in steady state at the first sample; the first ~5 tau are still a
    warm-up for the spectrum (see :func:`synthesise`, which discards them).
    """
    dt = _require_uniform(series)
    vm = series.mean if v_mean is None else v_mean
    y = _apply_tf(series.v, dt, *rotor_filter_tf(radius_m, vm))
    src = f"{series.source}; rotor_average(radius_m={radius_m:g}, v_mean={vm:g})"
    return WindSeries(series.t, y, series.name, src)


def farm_average(
    series: WindSeries,
    n_turbines: int = 20,
    spacing_m: float = FARM_SPACING,
    decay: float = FARM_DECAY,
    v_mean: float | None = None,
) -> WindSeries:
    """Farm-average wind from one rotor-effective series through :func:`farm_filter_tf`."""
    dt = _require_uniform(series)
    vm = series.mean if v_mean is None else v_mean
    y = _apply_tf(series.v, dt, *farm_filter_tf(vm, n_turbines, spacing_m, decay))
    src = (
        f"{series.source}; farm_average(n_turbines={n_turbines}, spacing_m={spacing_m:g}, "
        f"decay={decay:g}, v_mean={vm:g})"
    )
    return WindSeries(series.t, y, series.name, src)


# --------------------------------------------------------------------------------------------
# Synthesis of the normal and extreme series
# --------------------------------------------------------------------------------------------

RADIUS_M = 46.05
"""Rotor radius of one 3 MW turbine [m] (DESIGN: rated power at 12 m/s with c_p,n 0.4254)."""

_KIND_DEFAULTS: dict[str, dict[str, object]] = {
    # NTM, class A; mean well inside 4-12 m/s (normal wind below rated, Sec. 6.4.1)
    "normal": dict(v_mean=8.5, i_ref=0.16, band=(4.0, 12.0)),
    # ETM, class A, V_ave of class I; higher mean and larger swings (Sec. 6.4.2)
    "extreme": dict(v_mean=10.25, i_ref=0.16, v_ave=10.0, c=2.0, band=None),
}


def synthesise(
    kind: str,
    seed: int,
    duration: float = 600.0,
    dt: float = 1.0,
    *,
    farm: bool = True,
    v_mean: float | None = None,
    i_ref: float | None = None,
    v_ave: float | None = None,
    c: float | None = None,
    hub_height: float = 80.0,
    radius_m: float = RADIUS_M,
    n_turbines: int = 20,
    spacing_m: float = FARM_SPACING,
    decay: float = FARM_DECAY,
    warmup: float | None = None,
    band: tuple[float, float] | None | str = "default",
) -> WindSeries:
    """A seeded synthetic wind series of ``kind`` "normal" (NTM) or "extreme" (ETM).

    Pipeline: point Kaimal turbulence at hub height (:func:`kaimal_series`, sigma from
    :func:`ntm_sigma` or :func:`etm_sigma`) plus ``v_mean`` -> :func:`rotor_average`
    -> :func:`farm_average` (unless ``farm=False``, Chapter 7's single turbine).  The record is
    generated ``warmup`` seconds longer (default: 5 x the slowest time constant of the rotor and
    farm filters, at least 100 s, the same with ``farm=False`` so both share one realisation)
    and the start dropped, so the output begins with the filters in steady state;
    t runs from 0 to ``duration`` [s] in steps ``dt`` [s].

    Defaults: normal v_mean 8.5 m/s, I_ref 0.16 (class A); extreme v_mean 10.25 m/s,
    I_ref 0.16, V_ave 10 m/s (class I), c = 2 m/s.

    ``band`` (m/s): a normal series must stay in [4, 12] m/s - below rated wind, so that MPPT
    never pitches (Sec. 6.4.1), and well above cut-in.  A series that leaves its band is not
    clipped: :class:`WindBandError` is raised, naming seed, time and value; choose another seed
    or pass ``band=None``.  The extreme series has no band (it may exceed rated wind).
    """
    if kind not in _KIND_DEFAULTS:
        raise ValueError(f"unknown wind kind {kind!r}; expected one of {sorted(_KIND_DEFAULTS)}")
    d = _KIND_DEFAULTS[kind]
    vm = float(d["v_mean"] if v_mean is None else v_mean)  # type: ignore[arg-type]
    ir = float(d["i_ref"] if i_ref is None else i_ref)  # type: ignore[arg-type]
    if kind == "normal":
        if v_ave is not None or c is not None:
            raise ValueError("v_ave and c belong to the extreme (ETM) kind")
        sigma = ntm_sigma(vm, ir)
        extra = ""
    else:
        va = float(d["v_ave"] if v_ave is None else v_ave)  # type: ignore[arg-type]
        cc = float(d["c"] if c is None else c)  # type: ignore[arg-type]
        sigma = etm_sigma(vm, ir, va, cc)
        extra = f", v_ave={va:g}, c={cc:g}"
    bnd = d["band"] if isinstance(band, str) and band == "default" else band
    if isinstance(bnd, str):
        raise ValueError(f"band must be (lo, hi), None or 'default', got {band!r}")

    # warm-up from both filters even when farm=False, so that farm=True/False with one seed
    # share the same underlying realisation (same record length)
    tau_slow = ROTOR_GAMMA * radius_m / vm * ROTOR_B / math.sqrt(ROTOR_A)
    tau_slow = max(tau_slow, float(farm_filter_tf(vm, n_turbines, spacing_m, decay)[1][0]))
    warm = max(100.0, 5.0 * tau_slow) if warmup is None else float(warmup)
    n_warm = int(math.ceil(warm / dt))
    n_out = int(round(duration / dt)) + 1

    _, u = kaimal_series(vm, sigma, (n_warm + n_out - 1) * dt, dt, seed, hub_height)
    v = vm + u
    v = _apply_tf(v, dt, *rotor_filter_tf(radius_m, vm))
    if farm:
        v = _apply_tf(v, dt, *farm_filter_tf(vm, n_turbines, spacing_m, decay))
    v = v[n_warm:]
    t = np.arange(n_out) * dt

    source = (
        f"wtcontrol.wind.synthesise(kind={kind!r}, seed={seed}, duration={duration:g}, "
        f"dt={dt:g}, farm={farm}, v_mean={vm:g}, i_ref={ir:g}{extra}, hub_height={hub_height:g}, "
        f"radius_m={radius_m:g}, n_turbines={n_turbines}, spacing_m={spacing_m:g}, "
        f"decay={decay:g}, warmup={n_warm * dt:g}); sigma_point={sigma:.4f} m/s"
    )
    name = f"{kind}{'' if farm else '_turbine'}_seed{seed}"
    if bnd is not None:
        lo, hi = bnd
        bad = np.flatnonzero((v < lo) | (v > hi))
        if bad.size:
            i = int(bad[0])
            raise WindBandError(
                f"{name}: wind leaves the {kind} band {lo:g}-{hi:g} m/s at t = {t[i]:g} s: "
                f"{v[i]:.3f} m/s (seed {seed}); choose another seed or pass band=None"
            )
    return WindSeries(t, v, name, source)


# --------------------------------------------------------------------------------------------
# Reference series and seed selection
# --------------------------------------------------------------------------------------------


def _largest_drops(v: np.ndarray, dt: float, span: float = 30.0, sep: float = 60.0) -> list[float]:
    """The two largest drops v(t) - v(t + span) [m/s] whose start times are >= sep apart."""
    k = int(round(span / dt))
    drop = v[:-k] - v[k:]
    first = int(np.argmax(drop))
    far = np.abs(np.arange(drop.size) - first) * dt >= sep
    second = float(np.max(drop[far])) if np.any(far) else 0.0
    return [float(drop[first]), second]


SEED_CANDIDATES: dict[str, range] = {"normal": range(0, 50), "extreme": range(100, 150)}
"""Seeds scanned by :func:`select_seed`; disjoint, so the two kinds do not share phases."""


def select_seed(
    kind: str, seeds: Sequence[int] | None = None, margin: float = 0.25, **kwargs: object
) -> tuple[int, float]:
    """Pick a reference seed; returns (seed, score).

    Criterion: among the seeds (default :data:`SEED_CANDIDATES`: 0-49 normal, 100-149
    extreme) whose series - farm-filtered and, for "normal", also the single-turbine version -
    stay inside their band with ``margin`` [m/s] to spare (normal: 4.25-11.75 m/s), the largest
    sum of the two largest 30-s drops with starts at least 60 s apart: the thesis's normal
    series has two gust-then-drop events (Sec. 6.3.1).  Ties go to the first seed.
    ``kwargs`` go to :func:`synthesise`.
    """
    if seeds is None:
        seeds = SEED_CANDIDATES[kind]
    lo_hi = _KIND_DEFAULTS[kind]["band"]
    band = None if lo_hi is None else (lo_hi[0] + margin, lo_hi[1] - margin)  # type: ignore[index]
    best: tuple[int, float] | None = None
    for s in seeds:
        try:
            ser = synthesise(kind, s, band=band, **kwargs)  # type: ignore[arg-type]
            if kind == "normal":
                synthesise(kind, s, band=band, **{**kwargs, "farm": False})  # type: ignore[arg-type]
        except WindBandError:
            continue
        score = sum(_largest_drops(ser.v, ser.dt or 1.0))
        if best is None or score > best[1]:
            best = (int(s), score)
    if best is None:
        raise WindBandError(f"no seed among {list(seeds)} keeps the {kind} series in its band")
    return best


_COMMON: dict[str, object] = dict(
    duration=600.0,
    dt=1.0,
    hub_height=80.0,
    radius_m=RADIUS_M,
    n_turbines=20,
    spacing_m=FARM_SPACING,
    decay=FARM_DECAY,
)
REFERENCE: dict[str, dict[str, object]] = {
    # seed 40 = select_seed("normal"): two largest separated 30-s drops 2.33 + 1.42 m/s
    "normal": dict(kind="normal", seed=40, farm=True, v_mean=8.5, i_ref=0.16, **_COMMON),
    # seed 145 = select_seed("extreme"): two largest separated 30-s drops 4.29 + 4.15 m/s
    "extreme": dict(
        kind="extreme", seed=145, farm=True, v_mean=10.25, i_ref=0.16, v_ave=10.0, c=2.0, **_COMMON
    ),
    # Sec. 7.2.3: the normal series without the farm filter (same seed)
    "normal_turbine": dict(kind="normal", seed=40, farm=False, v_mean=8.5, i_ref=0.16, **_COMMON),
}
"""Reference series: name -> :func:`synthesise` arguments.  Shipped as data/wind_<name>.csv."""


def regenerate_reference(name: str) -> WindSeries:
    """Recompute reference series ``name`` ("normal", "extreme", "normal_turbine") from its seed."""
    if name not in REFERENCE:
        raise ValueError(f"unknown reference series {name!r}; expected one of {sorted(REFERENCE)}")
    args = dict(REFERENCE[name])
    kind = str(args.pop("kind"))
    seed = int(args.pop("seed"))  # type: ignore[call-overload]
    ser = synthesise(kind, seed, **args)  # type: ignore[arg-type]
    return WindSeries(ser.t, ser.v, name, ser.source)


def _data_file(name: str):
    return resources.files("wtcontrol").joinpath("data").joinpath(f"wind_{name}.csv")


def reference_series(name: str, duration: float | None = None) -> WindSeries:
    """Load shipped reference series ``name`` ("normal", "extreme", "normal_turbine").

    ``duration`` [s] keeps 0 <= t <= duration (at most the shipped 600 s).
    """
    if name not in REFERENCE:
        raise ValueError(f"unknown reference series {name!r}; expected one of {sorted(REFERENCE)}")
    with resources.as_file(_data_file(name)) as path:
        ser = read_wind_csv(path, name=name)
    if duration is not None:
        if duration > ser.duration + 1e-9:
            raise ValueError(
                f"reference series {name!r} is {ser.duration:g} s long; asked for {duration:g} s"
            )
        ser = ser.window(ser.t[0], ser.t[0] + duration)
    return ser


def _write_reference(name: str, directory: Path | None = None) -> Path:
    """Write the regenerated reference series ``name`` into ``directory`` (default: the
    current folder; never the installed package -- copy the file into ``wtcontrol/data`` of
    a source tree by hand to update the shipped series)."""
    ser = regenerate_reference(name)
    directory = Path.cwd() if directory is None else Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    stats = (
        f"mean {ser.mean:.4f} m/s, std {ser.std:.4f} m/s, "
        f"min {float(ser.v.min()):.4f} m/s, max {float(ser.v.max()):.4f} m/s"
    )
    comment = (
        "synthetic substitute for the thesis's private measured series (Sec. 3.9); "
        f"regenerate with: python -m wtcontrol.wind regenerate {name}\n{stats}"
    )
    return ser.to_csv(directory / f"wind_{name}.csv", comment=comment)


def _main(argv: Sequence[str]) -> int:
    usage = ("usage: python -m wtcontrol.wind regenerate [--out DIR] ["
             + "|".join(REFERENCE) + " ...]   (DIR defaults to the current folder)")
    if not argv or argv[0] != "regenerate":
        sys.stderr.write(usage + "\n")
        return 2
    names = list(argv[1:])
    out = None
    if "--out" in names:
        k = names.index("--out")
        if k + 1 >= len(names):
            sys.stderr.write(usage + "\n")
            return 2
        out = Path(names[k + 1])
        del names[k:k + 2]
    names = names or list(REFERENCE)
    for n in names:
        if n not in REFERENCE:
            sys.stderr.write(f"unknown reference series {n!r}\n{usage}\n")
            return 2
    for n in names:
        path = _write_reference(n, out)
        sys.stdout.write(f"wrote {path}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(_main(sys.argv[1:]))
