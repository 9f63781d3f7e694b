"""Wind speed series: load, check, synthesise (IEC 61400-1 Kaimal, coherent farm field), filter.

The thesis drives every study with measured 1-s wind series (Sec. 3.9): a "normal" and an
"extreme" series, both processed to represent (i) the wind averaged over one rotor and (ii) the
wind averaged over the whole farm.  The measurements are private, so this module substitutes
seeded synthetic series, built from stated sources:

    turbulence: IEC 61400-1 ed. 3, declared as a :class:`Turbulence` (class and percentile, or TI)
      normal:  NTM, class B, *expected* sigma_1 = I_ref (0.75 V + 3.8)  (TI 16.8 % at 8.5 m/s)
      extreme: ETM, class A, V_ave 10 m/s, c = 2 m/s                   (its stated basis)
    field (the default, ``model="farm-scale"``): :mod:`wtcontrol.models.farm_wind` -- every
      turbine's rotor-effective wind with the coherence between turbines of Sorensen et al.
      (2008), Kaimal + low-frequency spectrum, on the compact layout (rows of 5 across the
      wind, 4 deep, 7 D apart) -> the farm's = mean of the 20 turbines
    field (``model="iec"``): pyconturb (DTU), Kaimal spectra with IEC coherence, at 12
      points on each of the 20 rotor discs of one row across the wind, 5 D apart, hub 80 m
      -> each turbine's rotor-effective wind = mean over its disc points
      -> the farm's = mean of the 20 turbines

The IEC field is computed once per seed (at unit turbulence, rescaled to each level) and
kept in the user cache (``wtcontrol.runtime.cache.shared_dir("wind")``, keyed by the text
of this module and of :mod:`wtcontrol.models.turbulence`);
the farm-scale field takes ~4 ms a seed and is not cached.
The IEC model's cheap option (``method="filter"``, and the filtering of measured files in
:func:`read_wind_csv`) is one point Kaimal series through a rotor filter and a farm filter
whose gains and time constants are *fitted* to the IEC field's admittances
(:func:`rotor_filter_params`, :func:`farm_filter_params`).

Reference series (shipped under ``wtcontrol/data``, 600 s at 1 s, regenerated exactly from the
seeds in :data:`REFERENCE` by ``python -m wtcontrol.models.wind regenerate``):

``wind_normal.csv``
    normal kind, farm average.  Chapter 6 normal wind.
``wind_extreme.csv``
    extreme kind, farm average; higher and swinging more, above rated at times (Sec. 6.4.2).
``wind_normal_turbine.csv``
    turbine 0's rotor-effective wind of the normal series' field (Sec. 7.2.3 uses the normal
    series "not filtered according to the aggregated wind farm model").

Seeds: representative, not selected for events -- the seed (normal among 0-49, extreme among
100-149, so the kinds do not share phases) whose MPPT "0 deg" island nadir is the median over
those 50 seeds (of the two middle seeds, the upper: :func:`median_seed`; computed in
:mod:`wtcontrol.analysis.calibration`).

Units: time [s], wind speed [m/s], frequency [Hz], lengths [m].
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
import sys
import tempfile
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
from scipy import optimize, signal

from ..core.errors import EXIT_INPUT, WtcontrolError
from .turbulence import (
    DISC_POINTS,
    EXTREME_TURBULENCE,
    FARM_SPACING_D,
    HUB_HEIGHT,
    N_TURBINES,
    NORMAL_TURBULENCE,
    TURBULENCE_CLASSES,
    CoherentWind,
    Turbulence,
    disc_points,
    etm_sigma,
    farm_admittance,
    farm_layout,
    field_points,
    iec_coherence,
    kaimal_length_scale,
    kaimal_psd,
    kaimal_series,
    ntm_sigma,
    rotor_admittance,
    rotor_radius,
)

__all__ = [
    "CoherentWind",
    "DISC_POINTS",
    "EXTREME_TURBULENCE",
    "NORMAL_TURBULENCE",
    "REFERENCE",
    "REFERENCE_SEEDS",
    "REPRESENTS",
    "TURBULENCE_CLASSES",
    "Turbulence",
    "V_MAX",
    "WindBandError",
    "WindDataError",
    "WindSeries",
    "check_wind",
    "constant_series",
    "demo_series",
    "etm_sigma",
    "coherent_field",
    "farm_admittance",
    "farm_filter_params",
    "farm_layout",
    "field_points",
    "iec_coherence",
    "median_seed",
    "point_field",
    "rotor_admittance",
    "rotor_filter_params",
    "rotor_radius",
    "turbine_winds",
    "disc_points",
    "farm_average",
    "farm_filter_tf",
    "kaimal_length_scale",
    "kaimal_psd",
    "kaimal_series",
    "ntm_sigma",
    "read_wind_csv",
    "reference_series",
    "regenerate_reference",
    "represent",
    "rotor_average",
    "rotor_filter_tf",
    "synthesise",
]

V_MAX = 60.0
"""Largest accepted wind speed [m/s]; anything above is taken to be a unit or data error."""

REFERENCE_SEEDS: dict[str, int] = {"normal": 37, "extreme": 126}
"""Seeds of the reference series: per kind, the median seed (:func:`median_seed`: of the two
middle seeds of 50, the one with the higher nadir) of the MPPT "0 deg" nadir (22 % island,
calibrated T_w, the default farm-scale wind) over the 50 candidates (normal: nadir 49.602 Hz,
median 49.600 Hz, the other middle seed 2 at 49.598 Hz; extreme: 48.405 Hz, median
48.402 Hz); from :func:`wtcontrol.analysis.calibration.reference_seeds`."""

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
        from ..runtime.files import write_text_atomic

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


REPRESENTS = ("point", "rotor", "farm")
"""What a wind series stands for: the wind at one ``"point"`` (a met mast, a nacelle
anemometer), one rotor's effective wind (``"rotor"``), or the farm-average wind (``"farm"``)."""


def represent(series: WindSeries, represents: str, target: str = "farm") -> WindSeries:
    """The series as the wind that drives ``target`` ("farm": the aggregated farm of the
    island, Sec. 3.3; "rotor": one turbine), given what it ``represents``.

    Filtering applied (the fitted cheap filters, about the series mean)::

        represents   target "farm"                            target "rotor"
        point        rotor_average, then farm_average         rotor_average
        rotor        farm_average                             (as is)
        farm         (as is)                                  error: cannot be undone

    A point series is not what a rotor sees: one anemometer's 3-s dip would otherwise take
    all 20 rotors down at once.
    """
    if represents not in REPRESENTS:
        raise WindDataError(f"{series.source}: represents = {represents!r}; expected one of "
                            f"{REPRESENTS}")
    if target not in ("farm", "rotor"):
        raise WindDataError(f"{series.source}: target = {target!r}; expected 'farm' or 'rotor'")
    if target == "rotor" and represents == "farm":
        raise WindDataError(f"{series.source}: a farm-average series cannot drive one turbine "
                            "(the averaging cannot be undone); give a point or rotor series")
    out = series
    if represents == "point":
        out = rotor_average(out)
    if target == "farm" and represents in ("point", "rotor"):
        out = farm_average(out)
    return out


def read_wind_csv(path: str | os.PathLike[str], name: str | None = None, *,
                  represents: str = "farm", target: str = "farm") -> WindSeries:
    """Read a wind series from CSV: time [s], wind speed [m/s].

    ``represents`` says what the file is -- ``"point"`` (one anemometer: met mast, nacelle),
    ``"rotor"`` (one rotor's effective wind) or ``"farm"`` (the farm average; the default,
    read as is) -- and the series is filtered into the wind that drives ``target``
    (``"farm"``, the aggregated farm, or ``"rotor"``, one turbine) by :func:`represent`.

    Format: comma-separated; blank lines and lines starting with ``#`` are skipped; the first
    other line may be a header.  A header that names the time column (``time_s``, ``time``,
    ``t``) and the wind column (``wind_ms``, ``wind``, ``v``, ``speed``, ...) is followed, in
    any column order and with any number of other columns; without names two columns are
    taken as (time, speed), and columns that look swapped are an error saying so.  Every
    failure raises :class:`WindDataError` naming the file and the line number (1-based, as an
    editor shows it) and the offending value: missing file, empty file, a row that is not the
    expected numeric columns, and everything :func:`check_wind` rejects.

    Parameters
    ----------
    path : str or path-like
        The CSV file.
    name : str, optional
        The series' name (default: the file's stem).
    represents : {"farm", "rotor", "point"}
        What the file's wind is: the farm average (read as is), one rotor's effective wind,
        or one point (an anemometer).
    target : {"farm", "rotor"}
        The wind the series is to drive: the aggregated farm or one turbine.

    Returns
    -------
    WindSeries
        Time [s] and wind speed [m/s], filtered from ``represents`` to ``target``; its
        ``source`` names the file and the filters.

    Raises
    ------
    WindDataError
        If the file is missing, empty or not numeric, its series has gaps, NaNs, decreasing
        times or implausible speeds (the message names the file and the line), or
        ``represents`` or ``target`` is not one of the names above.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import wtcontrol as wt
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "mast.csv"
    ...     _ = path.write_text("time_s,wind_ms\\n0,8.0\\n1,8.4\\n2,7.9\\n3,8.2\\n")
    ...     wind = wt.read_wind_csv(path)
    >>> wind.name, len(wind), wind.duration
    ('mast', 4, 3.0)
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
    if represents not in REPRESENTS:
        raise WindDataError(f"{where}: represents = {represents!r}; expected one of "
                            f"{REPRESENTS}")
    ser = WindSeries(t, v, name or path.stem, where)
    if represents == target:
        return ser
    out = represent(ser, represents, target)
    return WindSeries(out.t, out.v, ser.name,
                      f"{out.source}; read as {represents!r} for the {target}")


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


# --------------------------------------------------------------------------------------------
# IEC 61400-1 turbulence and the Kaimal spectrum
# --------------------------------------------------------------------------------------------

_COH_FILES: dict[str, str] = {}
_COH_DIR: list[tuple[int, str]] = []


def _coherence_file(spat, key: str, freq: np.ndarray, v_mean: float, l_c: float) -> str:
    """An HDF5 file of the field's Cholesky-factored IEC coherence, computed once per process
    and geometry (pyconturb's ``generate_coherence_file``) in a temporary folder removed at
    exit.  The coherence does not depend on the seed, so a run over many seeds factors it
    once."""
    key = f"{os.getpid()}-{key}"  # a forked worker must not share its parent's files
    if key in _COH_FILES:
        return _COH_FILES[key]
    import atexit
    import shutil

    from pyconturb.coherence import generate_coherence_file

    if not _COH_DIR or _COH_DIR[0][0] != os.getpid():
        _COH_DIR[:] = [(os.getpid(), tempfile.mkdtemp(prefix="wtcontrol-coherence-"))]
        atexit.register(shutil.rmtree, _COH_DIR[0][1], True)
    path = os.path.join(_COH_DIR[0][1], f"coh-{key}.h5")
    generate_coherence_file(spat, path, freq=freq, coh_model="iec", nf_chunk=64,
                            u_ref=float(v_mean), l_c=float(l_c))
    _COH_FILES[key] = path
    return path


def point_field(
    points: np.ndarray,
    v_mean: float,
    sigma: float,
    duration: float,
    dt: float,
    seed: int,
    hub_height: float = HUB_HEIGHT,
) -> tuple[np.ndarray, np.ndarray]:
    """Longitudinal wind [m/s] at ``points`` (y, z) [m]: pyconturb's unconstrained field.

    ``pyconturb.gen_turb`` with the IEC coherence (``coh_model="iec"``, L_c from
    :func:`kaimal_length_scale`), the Kaimal spectrum :func:`kaimal_psd` at every point with the
    hub-height length scale, standard deviation ``sigma`` at every point and a uniform mean
    ``v_mean`` (no shear: the mean is the hub's).  n = round(duration/dt) + 1 samples at t =
    0, dt, ...; like any such synthesis the record is periodic and each point's sample std is
    ``sigma`` (the spectrum is scaled to the resolved band 1/(n dt) .. 1/(2 dt)).

    The coherence is factored once (:func:`_coherence_file`) and ``gen_turb`` reads it one
    frequency at a time (``nf_chunk=1``): with a larger ``nf_chunk``, pyconturb 2.7's
    ``gen_turb`` takes every nf_chunk-th frequency's coherence from the previous chunk's first
    line (f = 0 for the first chunk).  pyconturb seeds numpy's global generator; its state is
    restored afterwards.  Returns (t, v) with v of shape (n, n_points).
    """
    try:
        import pandas as pd
        from pyconturb import gen_turb
        from pyconturb._utils import get_freq
        from pyconturb.sig_models import constant_sig
        from pyconturb.wind_profiles import constant_profile
    except ImportError as exc:  # pragma: no cover - pyconturb is a dependency
        raise ImportError("the coherent wind field needs pyconturb (pip install pyconturb); "
                          "or use synthesise(..., method='filter')") from exc
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
        raise ValueError(f"points must be an (n >= 2, 2) array of (y, z) [m], got {pts.shape}")
    n = int(round(duration / dt)) + 1
    l_u = kaimal_length_scale(hub_height)

    def spec(f, spat_df, u_ref=v_mean, **_):
        s = kaimal_psd(np.reshape(f, (-1, 1)), 1.0, u_ref, l_u)
        return np.repeat(s, spat_df.shape[1], axis=1)

    npt = pts.shape[0]
    spat = pd.DataFrame([[0] * npt, [0.0] * npt, list(pts[:, 0]), list(pts[:, 1])],
                        index=["k", "x", "y", "z"])
    freq = get_freq(T=n * dt, nt=n)[1]
    import hashlib

    key = hashlib.sha256(pts.tobytes() + repr((float(v_mean), n, float(dt), l_u)).encode())
    coh_file = _coherence_file(spat, key.hexdigest()[:20], freq, v_mean, l_u)
    state = np.random.get_state()  # noqa: NPY002 - pyconturb uses the legacy global RNG
    try:
        with warnings.catch_warnings():
            # pyconturb 2.7 calls DataFrame.drop(inplace=True), deprecated in pandas 3.x
            warnings.filterwarnings("ignore", message="The inplace keyword", category=Warning)
            df = gen_turb(spat, T=n * dt, nt=n, wsp_func=constant_profile,
                          sig_func=constant_sig, spec_func=spec, u_ref=float(v_mean),
                          sig_vals=[float(sigma)], comps=[0], l_c=l_u, seed=int(seed),
                          coh_file=coh_file, nf_chunk=1)
    finally:
        np.random.set_state(state)  # noqa: NPY002
    return np.arange(n) * dt, np.ascontiguousarray(df.to_numpy(dtype=float))


def _field_key(args: dict[str, object]) -> str:
    """The cache key of a field: its arguments, the text of this module and of
    :mod:`wtcontrol.models.turbulence` (every function that makes the field lives in them)
    and the versions of the libraries that compute it."""
    return hashlib.sha256((repr(sorted(args.items())) + _field_code()).encode()).hexdigest()[:20]


@functools.cache
def _field_code() -> str:
    from importlib.metadata import PackageNotFoundError, version

    vers = []
    for lib in ("pyconturb", "numpy", "scipy", "pandas"):
        try:
            vers.append(f"{lib} {version(lib)}")
        except PackageNotFoundError:  # pragma: no cover - metadata missing: key on the name
            vers.append(f"{lib} ?")
    from . import turbulence

    src = hashlib.sha256(Path(__file__).read_bytes()
                         + Path(turbulence.__file__).read_bytes()).hexdigest()
    return f"; wind.py {src}; " + ", ".join(vers)


def coherent_field(
    v_mean: float,
    sigma: float,
    duration: float,
    dt: float,
    seed: int,
    *,
    n_turbines: int = N_TURBINES,
    spacing_m: float | None = None,
    radius_m: float | None = None,
    n_disc: int = DISC_POINTS,
    hub_height: float = HUB_HEIGHT,
    cache: bool = True,
) -> CoherentWind:
    """The farm's coherent wind for one seed: :func:`point_field` over :func:`field_points`
    (the stated layout, ``n_disc`` points per disc), averaged per rotor.

    Computed once per seed and geometry at unit sigma, rescaled to ``sigma``, and kept in the
    user cache (``wtcontrol.runtime.cache.shared_dir("wind")``, one ``.npy`` per seed and settings
    keyed by the arguments, this module's text and the library versions, written atomically;
    never in the package; kept across source edits elsewhere).  A 600-s, 20-turbine field
    takes ~2 s to factor the coherence (once per process and geometry) and ~0.5 s per seed
    (2-core machine, unloaded).
    """
    r_m = rotor_radius() if radius_m is None else float(radius_m)
    s_m = FARM_SPACING_D * 2.0 * r_m if spacing_m is None else float(spacing_m)
    args = dict(v_mean=float(v_mean), sigma=round(float(sigma), 12), duration=float(duration),
                dt=float(dt), seed=int(seed), n_turbines=int(n_turbines), spacing_m=s_m,
                radius_m=r_m, n_disc=int(n_disc), hub_height=float(hub_height))
    source = ("wtcontrol.models.wind.coherent_field(" + ", ".join(f"{k}={v:g}" for k, v in args.items())
              + "): pyconturb, Kaimal spectra, IEC coherence, one row across the wind")
    # The field is v_mean + sigma * (a unit-sigma field of the seed): pyconturb scales the
    # spectrum of every point to sigma and the coherence does not depend on it.  So one
    # unit-sigma fluctuation is made and cached per seed and geometry, and a turbulence
    # level is a rescaling of it (the robustness map varies the TI; tested against a field
    # made at that sigma directly).
    unit_args = dict(args, sigma=1.0, kind="unit fluctuation")
    path = None
    fluct = None
    if cache:
        from ..runtime.cache import shared_dir

        path = shared_dir("wind") / f"field-{_field_key(unit_args)}.npy"
        fluct = _load_field(path, remove_damaged=True)
    if fluct is None:
        pts = field_points(n_turbines, s_m, r_m, n_disc, hub_height)
        t, v = point_field(pts, v_mean, 1.0, duration, dt, seed, hub_height)
        # rounded to 1e-12 m/s, so that processes whose BLAS rounds differently in the last
        # bits (thread counts) use the same series
        fluct = (t, np.round(v.reshape(v.shape[0], n_turbines, n_disc).mean(axis=2)
                             - float(v_mean), 12))
        if path is not None:
            made = _load_field(path)  # another process made it meanwhile: use that one
            if made is not None:
                fluct = made
            else:
                from ..runtime.files import atomic_path

                with atomic_path(path) as tmp, open(tmp, "wb") as fh:
                    np.save(fh, np.vstack([fluct[0], fluct[1].T]), allow_pickle=False)
    t, u = fluct
    return CoherentWind(t, np.round(float(v_mean) + float(sigma) * u, 9), source)


def _load_field(path: Path, remove_damaged: bool = False) -> tuple[np.ndarray, np.ndarray] | None:
    """The cached (t, unit fluctuation) at ``path``, or None if there is none (a damaged
    file is removed with ``remove_damaged``, so that it is made again).  One ``.npy`` array,
    t in its first row and a turbine's fluctuation in each further row: loading it costs
    ~0.1 ms, a ``.npz`` (a zip archive) ~0.9 ms, a sweep pays it once a case."""
    if not path.is_file():
        return None
    try:
        a = np.load(path, allow_pickle=False)
    except (OSError, ValueError):
        a = None
    if a is None or a.ndim != 2 or a.shape[0] < 2:  # damaged, or not a field
        if remove_damaged:
            path.unlink(missing_ok=True)
        return None
    return a[0], np.ascontiguousarray(a[1:].T)


# --------------------------------------------------------------------------------------------
# The cheap path: rotor and farm filters fitted to the coherent field's admittances
# --------------------------------------------------------------------------------------------

ROTOR_A = 0.55
"""Shape constant a [-] of the rotor filter (the Sorensen, Hansen & Carlos Rosas 2002 form)."""
ROTOR_B = 1.3
"""Zero constant b [-] of the rotor filter form (kept from the earlier fit; the gain and time
scale are fitted, see :func:`rotor_filter_tf`)."""


def _fit_grid(dt: float = 1.0, duration: float = 600.0) -> np.ndarray:
    """Frequencies [Hz] a series of ``duration`` at ``dt`` resolves: 1/duration .. 1/(2 dt)."""
    return np.logspace(math.log10(1.0 / duration), math.log10(0.5 / dt), 80)


def _rotor_num_den(k: float, tau: float, floor: float) -> tuple[np.ndarray, np.ndarray]:
    a, b, r2 = ROTOR_A, ROTOR_B, math.sqrt(2.0)
    den = np.polymul([a * tau, r2], [b * tau / math.sqrt(a), 1.0])
    num = np.polyadd(k * np.array([b * tau, r2]), floor * den)
    return num, den


def _rotor_shape(w: np.ndarray, k: float, tau: float, floor: float = 0.0) -> np.ndarray:
    num, den = _rotor_num_den(k, tau, floor)
    s = 1j * w
    return np.abs(np.polyval(num, s) / np.polyval(den, s))


def _farm_shape(w: np.ndarray, k0: float, g: float, tau: float) -> np.ndarray:
    s = 1j * w
    return np.abs((k0 + g * tau * s) / (1.0 + tau * s))


_FIT_CACHE: dict[tuple, tuple[float, ...]] = {}


def _fit(kind: str, key: tuple, target, shape, x0: Sequence[float]) -> tuple[float, ...]:
    if (kind, key) in _FIT_CACHE:
        return _FIT_CACHE[(kind, key)]
    f, a = target()
    w = 2.0 * np.pi * f

    def res(logp: np.ndarray) -> np.ndarray:
        return np.log(shape(w, *np.exp(logp))) - np.log(a)

    sol = optimize.least_squares(res, np.log(np.asarray(x0, dtype=float)), method="lm")
    out = tuple(float(v) for v in np.exp(sol.x))
    _FIT_CACHE[(kind, key)] = out
    return out


def rotor_filter_params(
    v_mean: float, radius_m: float | None = None, n_disc: int = DISC_POINTS,
    hub_height: float = HUB_HEIGHT,
) -> tuple[float, float]:
    """(k_r, tau_r [s]) of :func:`rotor_filter_tf`: least-squares fit (log magnitude, 80
    log-spaced frequencies 1/600 .. 0.5 Hz) to :func:`rotor_admittance`."""
    r_m = rotor_radius() if radius_m is None else float(radius_m)
    key = (round(v_mean, 9), r_m, n_disc, hub_height)
    grid = _fit_grid()

    def target():
        return grid, rotor_admittance(grid, v_mean, r_m, n_disc, hub_height)

    floor = 1.0 / math.sqrt(n_disc)

    def shape(w, k, tau):
        return _rotor_shape(w, k, tau, floor)

    k, tau = _fit("rotor", key, target, shape, (0.6, 1.8 * r_m / v_mean))
    return k, tau


def rotor_filter_tf(
    v_mean: float, radius_m: float | None = None, n_disc: int = DISC_POINTS,
    hub_height: float = HUB_HEIGHT,
) -> tuple[np.ndarray, np.ndarray]:
    """Rotor filter (num, den) in s: point-wind fluctuation -> rotor-effective fluctuation.

    ::

        u_point --> [ k_r (sqrt2 + b tau s)/((sqrt2 + a tau s)(1 + b tau s/sqrt a)) + 1/sqrt n ] --> u_rotor

    The Sorensen et al. (2002) rational form (a = 0.55, b = 1.3) with its gain k_r and time
    scale tau fitted to the admittance of the coherent field's rotor average
    (:func:`rotor_admittance`, IEC coherence over n = :data:`DISC_POINTS` points), see
    :func:`rotor_filter_params`; the constant 1/sqrt n is that admittance's high-frequency
    limit (n independent points).  It acts on the fluctuation about the mean (k_r < 1: the IEC
    coherence is below 1 even at f = 0); :func:`rotor_average` adds the mean back.
    """
    if v_mean <= 0 or (radius_m is not None and radius_m <= 0):
        raise ValueError(f"radius_m and v_mean must be positive, got {radius_m}, {v_mean}")
    k, tau = rotor_filter_params(v_mean, radius_m, n_disc, hub_height)
    return _rotor_num_den(k, tau, 1.0 / math.sqrt(n_disc))


def farm_filter_params(
    v_mean: float,
    n_turbines: int = N_TURBINES,
    spacing_m: float | None = None,
    radius_m: float | None = None,
    n_disc: int = DISC_POINTS,
    hub_height: float = HUB_HEIGHT,
) -> tuple[float, float, float]:
    """(k_0, g, tau_f [s]) of :func:`farm_filter_tf`: least-squares fit (log magnitude, same
    grid as the rotor's) to :func:`farm_admittance` / :func:`rotor_admittance`."""
    r_m = rotor_radius() if radius_m is None else float(radius_m)
    s_m = FARM_SPACING_D * 2.0 * r_m if spacing_m is None else float(spacing_m)
    key = (round(v_mean, 9), n_turbines, s_m, r_m, n_disc, hub_height)
    grid = _fit_grid()

    def target():
        ratio = (farm_admittance(grid, v_mean, n_turbines, s_m, r_m, n_disc, hub_height)
                 / rotor_admittance(grid, v_mean, r_m, n_disc, hub_height))
        return grid, ratio

    x0 = (0.3, 1.0 / math.sqrt(n_turbines), s_m / v_mean)
    return _fit("farm", key, target, _farm_shape, x0)  # type: ignore[return-value]


def farm_filter_tf(
    v_mean: float,
    n_turbines: int = N_TURBINES,
    spacing_m: float | None = None,
    radius_m: float | None = None,
    n_disc: int = DISC_POINTS,
    hub_height: float = HUB_HEIGHT,
) -> tuple[np.ndarray, np.ndarray]:
    """Farm filter (num, den) in s: one rotor's fluctuation -> the farm-average fluctuation.

    ::

        u_rotor --> [ (k_0 + g tau_f s) / (1 + tau_f s) ] --> u_farm

    k_0, g, tau_f fitted to the coherent field's farm/rotor admittance ratio
    (:func:`farm_filter_params`); for one turbine the filter is 1.
    """
    if n_turbines < 1 or v_mean <= 0:
        raise ValueError("n_turbines >= 1 and a positive v_mean required")
    if n_turbines == 1:
        return np.array([1.0]), np.array([1.0])
    k0, g, tau = farm_filter_params(v_mean, n_turbines, spacing_m, radius_m, n_disc, hub_height)
    return np.array([g * tau, k0]), np.array([tau, 1.0])


def _apply_tf(v: np.ndarray, dt: float, num: np.ndarray, den: np.ndarray) -> np.ndarray:
    """Causal filtering by the Tustin discretisation, started in steady state at v[0]."""
    if len(den) == 1:
        return np.asarray(v, dtype=float) * (num[0] / den[0])
    b, a, _ = signal.cont2discrete((num, den), dt, method="bilinear")
    b = np.ravel(b)
    zi = signal.lfilter_zi(b, a) * v[0]
    y, _ = signal.lfilter(b, a, v, zi=zi)
    return y


def _apply_fluct(v: np.ndarray, dt: float, mean: float, num, den) -> np.ndarray:
    """Filter the fluctuation v - mean and add the mean back."""
    return mean + _apply_tf(np.asarray(v, dtype=float) - mean, dt, num, den)


def _require_uniform(series: WindSeries) -> float:
    dt = series.dt
    if dt is None:
        raise WindDataError(f"{series.source}: filtering needs a uniformly sampled series")
    return dt


def rotor_average(
    series: WindSeries, radius_m: float | None = None, v_mean: float | None = None
) -> WindSeries:
    """Rotor-effective wind from a point (hub) series through :func:`rotor_filter_tf`.

    ``radius_m`` [m] defaults to :func:`rotor_radius`; ``v_mean`` [m/s] sets the time scale
    and defaults to the series mean, about which the fluctuation is filtered.  The filter
    starts in steady state at the first sample.
    """
    dt = _require_uniform(series)
    r_m = rotor_radius() if radius_m is None else float(radius_m)
    vm = series.mean if v_mean is None else v_mean
    y = _apply_fluct(series.v, dt, series.mean, *rotor_filter_tf(vm, r_m))
    src = f"{series.source}; rotor_average(radius_m={r_m:g}, v_mean={vm:g})"
    return WindSeries(series.t, y, series.name, src)


def farm_average(
    series: WindSeries,
    n_turbines: int = N_TURBINES,
    spacing_m: float | None = None,
    v_mean: float | None = None,
) -> WindSeries:
    """Farm-average wind from one rotor-effective series through :func:`farm_filter_tf`."""
    dt = _require_uniform(series)
    vm = series.mean if v_mean is None else v_mean
    y = _apply_fluct(series.v, dt, series.mean, *farm_filter_tf(vm, n_turbines, spacing_m))
    src = f"{series.source}; farm_average(n_turbines={n_turbines}, v_mean={vm:g})"
    return WindSeries(series.t, y, series.name, src)


# --------------------------------------------------------------------------------------------
# Synthesis of the normal and extreme series
# --------------------------------------------------------------------------------------------

_KIND_DEFAULTS: dict[str, dict[str, object]] = {
    # mean well inside 4-12 m/s (normal wind below rated, Sec. 6.4.1)
    "normal": dict(v_mean=8.5, turbulence=NORMAL_TURBULENCE, band=(4.0, 12.0)),
    # higher mean and larger swings (Sec. 6.4.2)
    "extreme": dict(v_mean=10.25, turbulence=EXTREME_TURBULENCE, band=None),
}
METHODS = ("coherent", "filter", "direct")
"""How a series is made: ``"coherent"`` (the farm's field: every rotor, the farm their mean),
``"filter"`` (the IEC model's cheap path: fitted filters on point turbulence), ``"direct"``
(the farm-scale model's farm average as one series,
:func:`wtcontrol.models.farm_wind.farm_average_direct`)."""


def _resolve_turbulence(kind: str, turbulence: Turbulence | None, i_ref, v_ave, c, ti,
                        turb_class, percentile) -> Turbulence:
    base = turbulence or _KIND_DEFAULTS[kind]["turbulence"]
    assert isinstance(base, Turbulence)
    if kind == "normal" and (v_ave is not None or c is not None):
        raise ValueError("v_ave and c belong to the extreme (ETM) kind")
    if ti is not None:
        if any(x is not None for x in (i_ref, v_ave, c, turb_class, percentile)):
            raise ValueError("ti gives the turbulence directly: no i_ref, v_ave, c, turb_class "
                             "or percentile with it")
        return Turbulence("TI", ti=float(ti))
    changes: dict[str, object] = {}
    if turb_class is not None:
        changes.update(turb_class=turb_class, i_ref=None)
    if i_ref is not None:
        changes["i_ref"] = float(i_ref)
    if percentile is not None:
        changes["percentile"] = percentile
    if v_ave is not None:
        changes["v_ave"] = float(v_ave)
    if c is not None:
        changes["c"] = float(c)
    from dataclasses import replace

    return replace(base, **changes) if changes else base


def synthesise(
    kind: str,
    seed: int,
    duration: float = 600.0,
    dt: float = 1.0,
    *,
    farm: bool = True,
    turbine: int = 0,
    method: str = "coherent",
    v_mean: float | None = None,
    turbulence: Turbulence | None = None,
    turb_class: str | None = None,
    percentile: str | None = None,
    i_ref: float | None = None,
    ti: float | None = None,
    v_ave: float | None = None,
    c: float | None = None,
    hub_height: float = HUB_HEIGHT,
    radius_m: float | None = None,
    n_turbines: int = N_TURBINES,
    spacing_m: float | None = None,
    warmup: float | None = None,
    band: tuple[float, float] | None | str = "default",
    model: str | None = None,
    layout: str | None = None,
    decay_scale: float | None = None,
    lf_level: float | None = None,
) -> WindSeries:
    """A seeded synthetic wind series of the normal (NTM) or the extreme (ETM) kind.

    Turbulence (declared): ``turbulence`` (a :class:`Turbulence`), or the kind's default --
    :data:`NORMAL_TURBULENCE` (IEC NTM class B, expected sigma) or :data:`EXTREME_TURBULENCE`
    (ETM class A) -- changed by ``turb_class``, ``percentile`` ("expected" | "90%"),
    ``i_ref``, ``v_ave``, ``c``; or ``ti`` (sigma = ti v_mean) directly.

    ``method="coherent"`` (default): the farm's coherent field (:func:`coherent_field`,
    pyconturb, cached per seed); the farm series (``farm=True``) is the mean of the 20
    rotor-effective winds, ``farm=False`` gives turbine ``turbine``'s rotor-effective wind
    of the same field (the farm-scale model shifts it to the kind's mean over the window).
    ``method="filter"`` (the cheap option): point Kaimal turbulence (:func:`kaimal_series`)
    through the fitted :func:`rotor_filter_tf` and (``farm=True``) :func:`farm_filter_tf`,
    generated ``warmup`` s longer (default 5 x the slowest filter
    time constant, at least 100 s) with the start dropped.  t runs from 0 to ``duration``
    [s] in steps ``dt`` [s].  Default means: normal 8.5 m/s, extreme 10.25 m/s.

    ``band`` (m/s): a normal series must stay in [4, 12] m/s - below rated wind, so that MPPT
    never pitches (Sec. 6.4.1), and well above cut-in.  A series that leaves its band is not
    clipped: :class:`WindBandError` is raised, naming seed, time and value; choose another seed
    or pass ``band=None``.  The extreme series has no band (it may exceed rated wind).

    Parameters
    ----------
    kind : {"normal", "extreme"}
        The normal (NTM, mean 8.5 m/s) or the extreme (ETM, mean 10.25 m/s) kind.
    seed : int
        The random seed; the same seed gives the same series.
    duration : float
        Length [s].
    dt : float
        Sample time [s].
    farm : bool
        True: the farm average; False: one turbine's rotor-effective wind.
    turbine : int
        Which turbine's wind (0-based) with ``farm=False``.
    method : {"coherent", "filter", "direct"}
        The coherent field over the farm's rotors, the cheap filtered point series (the IEC
        model's), or the farm average as one series (the farm-scale model's).
    v_mean : float, optional
        Mean wind speed [m/s] (default: the kind's).
    turbulence : Turbulence, optional
        The declared turbulence (default: the kind's).
    turb_class : {"A+", "A", "B", "C"}, optional
        IEC turbulence class, changing the kind's default.
    percentile : {"expected", "90%"}, optional
        NTM standard deviation: the expected value or the 90 % design quantile.
    i_ref : float, optional
        Reference turbulence intensity I_ref [-], instead of the class's.
    ti : float, optional
        Turbulence intensity sigma / v_mean [-], instead of the IEC models.
    v_ave : float, optional
        ETM annual average wind speed [m/s].
    c : float, optional
        ETM constant c [m/s].
    hub_height : float
        Hub height [m] (sets the Kaimal length scale).
    radius_m : float, optional
        Rotor radius [m] (default: the thesis turbine's).
    n_turbines : int
        Turbines of the farm's field.
    spacing_m : float, optional
        Distance between neighbouring turbines [m] (default: the layout's 5 rotor
        diameters).
    warmup : float, optional
        Extra length [s] generated and dropped by the filter method.
    band : tuple of float, None or "default"
        ``(low, high)`` [m/s] the series must stay in; ``"default"`` is the kind's (normal:
        4-12 m/s; extreme: none); None checks nothing.
    model : {"farm-scale", "iec"}, optional
        The farm's wind model (default :data:`wtcontrol.models.farm_wind.DEFAULT_MODEL`;
        with ``method="filter"``, whose cheap path it is, ``"iec"``):
        ``"farm-scale"`` (:mod:`wtcontrol.models.farm_wind`: coherence between turbines after
        Sorensen et al. 2008, Kaimal + low-frequency spectrum; methods "coherent" and
        "direct") or ``"iec"`` (the pyconturb field, layout "row" only; methods "coherent"
        and "filter").
    layout : {"compact", "row"}, optional
        The farm's layout (farm-scale model; default "compact"; IEC: "row").
    decay_scale : float, optional
        Both coherence decay factors times this (> 0; farm-scale model, default 1).
    lf_level : float, optional
        Level of the low-frequency spectrum (>= 0; farm-scale model, default
        :data:`wtcontrol.models.farm_wind.LF_LEVEL`).

    Returns
    -------
    WindSeries
        Time [s] from 0 to ``duration`` and wind speed [m/s]; its ``source`` states the
        kind, seed, turbulence model and method.

    Raises
    ------
    WindBandError
        If the series leaves its band, naming the seed, the time and the value.
    ValueError
        If ``kind`` or ``method`` is unknown or a turbulence argument does not fit the kind.
    wtcontrol.models.farm_wind.WindModelError
        A bad wind-model setting (a ParameterError): unknown model or layout, a decay scale
        <= 0, a method the model does not make.

    Examples
    --------
    >>> import wtcontrol as wt
    >>> wind = wt.synthesise("normal", seed=3, duration=300.0, method="filter")
    >>> wind.duration, len(wind)
    (300.0, 301)
    >>> bool(4.0 <= wind.v.min() and wind.v.max() <= 12.0)  # the normal band (Sec. 6.4.1)
    True
    """
    from . import farm_wind

    if kind not in _KIND_DEFAULTS:
        raise ValueError(f"unknown wind kind {kind!r}; expected one of {sorted(_KIND_DEFAULTS)}")
    if method not in METHODS:
        raise ValueError(f"unknown wind method {method!r}; expected one of {METHODS}")
    wm = farm_wind.resolve(farm_wind.default_model(method) if model is None else model, layout,
                           decay_scale, lf_level, where=f"{kind} wind, seed {seed}")
    allowed = ("coherent", "filter") if wm["model"] == "iec" else ("coherent", "direct")
    if method not in allowed:
        raise farm_wind.WindModelError(
            f"{kind} wind, seed {seed}: method {method!r} with model = {wm['model']!r}; "
            f"that model makes {list(allowed)}")
    if method == "direct" and not farm:
        raise farm_wind.WindModelError(f"{kind} wind, seed {seed}: method 'direct' makes the "
                                       "farm average only (farm=True)")
    d = _KIND_DEFAULTS[kind]
    vm = float(d["v_mean"] if v_mean is None else v_mean)  # type: ignore[arg-type]
    turb = _resolve_turbulence(kind, turbulence, i_ref, v_ave, c, ti, turb_class, percentile)
    sigma = turb.sigma(vm)
    bnd = d["band"] if isinstance(band, str) and band == "default" else band
    if isinstance(bnd, str):
        raise ValueError(f"band must be (lo, hi), None or 'default', got {band!r}")
    if not 0 <= turbine < n_turbines:
        raise ValueError(f"turbine must be 0..{n_turbines - 1}, got {turbine}")
    r_m = rotor_radius() if radius_m is None else float(radius_m)
    n_out = int(round(duration / dt)) + 1
    t = np.arange(n_out) * dt

    if wm["model"] == "farm-scale":
        fkw = dict(layout=wm["layout"], n_turbines=n_turbines, spacing_m=spacing_m,
                   radius_m=r_m, decay_scale=wm["decay_scale"], lf_level=wm["lf_level"],
                   hub_height=hub_height)
        if method == "direct":
            _, v = farm_wind.farm_average_direct(vm, sigma, duration, dt, seed, **fkw)
            how = (f"farm-scale model, farm average synthesised directly, layout "
                   f"{wm['layout']!r}, decay_scale {wm['decay_scale']:g}, lf_level "
                   f"{wm['lf_level']:g}")
        else:
            fld = farm_wind.farm_field(vm, sigma, duration, dt, seed, **fkw)
            if farm:
                v, how = fld.farm, f"{fld.source}; farm mean"
            else:
                # one turbine's series stands for a rotor in the kind's mean wind: its own
                # 10-min mean is shifted to it (across the farm the slow fluctuations are
                # not all coherent, so a rotor's window mean differs from the farm's)
                col = fld.rotor[:, turbine]
                v = np.round(col - col.mean() + vm, 9)
                how = f"{fld.source}; turbine {turbine}, shifted to mean {vm:g} m/s"
    elif method == "coherent":
        fld = coherent_field(vm, sigma, duration, dt, seed, n_turbines=n_turbines,
                             spacing_m=spacing_m, radius_m=r_m, hub_height=hub_height)
        v = fld.farm if farm else fld.rotor[:, turbine]
        how = f"{fld.source}; {'farm mean' if farm else f'turbine {turbine}'}"
    else:
        num_r, den_r = rotor_filter_tf(vm, r_m, hub_height=hub_height)
        num_f, den_f = farm_filter_tf(vm, n_turbines, spacing_m, r_m, hub_height=hub_height)
        tau_slow = max(float(np.max(np.abs(1.0 / np.roots(den_r)))), float(den_f[0]))
        warm = max(100.0, 5.0 * tau_slow) if warmup is None else float(warmup)
        n_warm = int(math.ceil(warm / dt))
        _, u = kaimal_series(vm, sigma, (n_warm + n_out - 1) * dt, dt, seed, hub_height)
        u = _apply_tf(u, dt, num_r, den_r)
        if farm:
            u = _apply_tf(u, dt, num_f, den_f)
        v = vm + u[n_warm:]
        how = (f"fitted rotor{' and farm' if farm else ''} filters on point Kaimal turbulence, "
               f"warmup={n_warm * dt:g}")

    source = (
        f"wtcontrol.models.wind.synthesise(kind={kind!r}, seed={seed}, duration={duration:g}, "
        f"dt={dt:g}, farm={farm}, method={method!r}, model={wm['model']!r}, v_mean={vm:g}); "
        f"{turb.describe(vm)}; "
        f"{how}"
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


def turbine_winds(
    kind: str,
    seed: int,
    duration: float = 600.0,
    dt: float = 1.0,
    *,
    n_turbines: int = N_TURBINES,
    v_mean: float | None = None,
    turbulence: Turbulence | None = None,
    model: str | None = None,
    layout: str | None = None,
    decay_scale: float | None = None,
    lf_level: float | None = None,
    spacing_m: float | None = None,
) -> CoherentWind:
    """Every turbine's rotor-effective wind of the coherent field that
    ``synthesise(kind, seed, duration, dt)`` averages (same turbulence, mean, layout and
    cache): ``rotor[:, k]`` drives turbine k + 1 of an individual farm
    (``build_island(farm="individual")``), and its :attr:`CoherentWind.farm` mean is the
    aggregated farm's series.  No band check: a single rotor may leave the farm's band.
    ``model``, ``layout``, ``decay_scale``, ``lf_level``: as :func:`synthesise`."""
    from . import farm_wind

    if kind not in _KIND_DEFAULTS:
        raise ValueError(f"unknown wind kind {kind!r}; expected one of {sorted(_KIND_DEFAULTS)}")
    d = _KIND_DEFAULTS[kind]
    vm = float(d["v_mean"] if v_mean is None else v_mean)  # type: ignore[arg-type]
    turb = _resolve_turbulence(kind, turbulence, None, None, None, None, None, None)
    wm = farm_wind.resolve(farm_wind.DEFAULT_MODEL if model is None else model, layout,
                           decay_scale, lf_level, where=f"{kind} wind, seed {seed}")
    if wm["model"] == "farm-scale":
        return farm_wind.farm_field(vm, turb.sigma(vm), duration, dt, seed,
                                    layout=wm["layout"], n_turbines=n_turbines,
                                    spacing_m=spacing_m, decay_scale=wm["decay_scale"],
                                    lf_level=wm["lf_level"])
    return coherent_field(vm, turb.sigma(vm), duration, dt, seed, n_turbines=n_turbines,
                          spacing_m=spacing_m)


# --------------------------------------------------------------------------------------------
# Reference series and seed selection
# --------------------------------------------------------------------------------------------


SEED_CANDIDATES: dict[str, range] = {"normal": range(0, 50), "extreme": range(100, 150)}
"""Seeds from which the reference series are chosen; disjoint, so the two kinds do not share
phases."""


def median_seed(values: dict[int, float]) -> int:
    """The median seed of ``values`` (seed -> value): the seed ranked n // 2 (0-based) in
    ascending value (ties: the smaller seed first).  For an odd count its value is the median;
    for an even count (50) it is the upper of the two middle seeds, which are equally near the
    median by construction -- a fixed rule rather than a floating-point tie-break.  How the
    reference series are chosen to be representative."""
    if not values:
        raise ValueError("median_seed needs at least one seed")
    order = sorted(values, key=lambda s: (values[s], s))
    return int(order[len(order) // 2])


_COMMON: dict[str, object] = dict(duration=600.0, dt=1.0)
REFERENCE: dict[str, dict[str, object]] = {
    # seed: the median seed (median_seed) among 0-49 of the MPPT "0 deg" nadir in the 22 % island
    # (wtcontrol.analysis.calibration.reference_seeds); not chosen for its events
    "normal": dict(kind="normal", seed=REFERENCE_SEEDS["normal"], farm=True, **_COMMON),
    # the same rule among 100-149 in extreme wind
    "extreme": dict(kind="extreme", seed=REFERENCE_SEEDS["extreme"], farm=True, **_COMMON),
    # Sec. 7.2.3: one turbine's rotor-effective wind of the normal series' field (same seed)
    "normal_turbine": dict(kind="normal", seed=REFERENCE_SEEDS["normal"], farm=False,
                           **_COMMON),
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
    """Load a reference wind series shipped with wtcontrol.

    Parameters
    ----------
    name : {"normal", "extreme", "normal_turbine"}
        The farm-average normal and extreme series of Ch. 6, or one turbine's
        rotor-effective normal wind (the black start of Sec. 7.2.3).
    duration : float, optional
        Keep 0 <= t <= duration [s] (at most the shipped 600 s).

    Returns
    -------
    WindSeries
        Time [s] at 1-s samples and wind speed [m/s].

    Raises
    ------
    ValueError
        If ``name`` is unknown or ``duration`` longer than the series.

    Examples
    --------
    >>> import wtcontrol as wt
    >>> wind = wt.reference_series("normal")
    >>> wind.duration, wind.dt
    (600.0, 1.0)
    >>> wt.reference_series("extreme", duration=120.0).duration
    120.0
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
        f"regenerate with: python -m wtcontrol.models.wind regenerate {name}\n{stats}"
    )
    return ser.to_csv(directory / f"wind_{name}.csv", comment=comment)


def _main(argv: Sequence[str]) -> int:
    usage = ("usage: python -m wtcontrol.models.wind regenerate [--out DIR] ["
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
