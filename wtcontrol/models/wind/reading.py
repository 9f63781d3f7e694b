"""Reading a wind series from a CSV file, and what a series stands for (point, rotor, farm).

:func:`read_wind_csv` checks a file line by line (every failure names the file, the line
and the value) and filters it by :func:`represent` from what it ``represents`` into the
wind that drives its target, with the fitted filters of :mod:`wtcontrol.models.wind.filters`.

Units: time [s], wind speed [m/s].
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .filters import farm_average, rotor_average
from .series import WindDataError, WindSeries, _check

__all__ = ["REPRESENTS", "read_wind_csv", "represent"]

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
    """The series as the wind that drives ``target``, given what it ``represents``.

    ``target`` "farm": the aggregated farm of the island, Sec. 3.3; "rotor": one turbine.

    Filtering applied (the fitted cheap filters, about the series mean)::

        represents   target "farm"                            target "rotor"
        point        rotor_average, then farm_average         rotor_average
        rotor        farm_average                             (as is)
        farm         (as is)                                  error: cannot be undone

    A point series is not what a rotor sees: one anemometer's 3-s dip would otherwise take
    all 20 rotors down at once.

    Parameters
    ----------
    series : WindSeries
        The series (uniformly sampled if it is filtered).
    represents : {"point", "rotor", "farm"}
        What the series is (:data:`REPRESENTS`).
    target : {"farm", "rotor"}, optional
        What it drives.

    Returns
    -------
    WindSeries
        The filtered series [m/s] (``series`` itself if no filter applies).

    Raises
    ------
    WindDataError
        If ``represents`` or ``target`` is unknown, a farm series is to drive one rotor, or a
        series to filter is not uniformly sampled.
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
