"""The reference series shipped under ``wtcontrol/data`` and how their seeds are chosen.

Three series (600 s at 1 s), regenerated exactly from the seeds in :data:`REFERENCE` by
``python -m wtcontrol.models.wind regenerate`` (:func:`regenerate_reference`); the seed of each
kind is the median seed (:func:`median_seed`) of the MPPT "0 deg" island nadir over
:data:`SEED_CANDIDATES`, computed in :mod:`wtcontrol.analysis.calibration`.

Units: time [s], wind speed [m/s].
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from importlib import resources
from pathlib import Path

from .reading import read_wind_csv
from .series import WindSeries
from .synthesis import synthesise

__all__ = [
    "REFERENCE",
    "REFERENCE_SEEDS",
    "SEED_CANDIDATES",
    "median_seed",
    "reference_series",
    "regenerate_reference",
]


REFERENCE_SEEDS: dict[str, int] = {"normal": 32, "extreme": 138}
"""Seeds of the reference series: per kind, the median seed (:func:`median_seed`: of the two
middle seeds of 50, the one with the higher nadir) of the MPPT "0 deg" nadir (22 % island,
calibrated T_w, the default farm-scale wind) over the 50 candidates (normal: nadir 49.605 Hz,
median 49.599 Hz, the other middle seed 20 at 49.593 Hz; extreme: 48.384 Hz, median
48.383 Hz); from :func:`wtcontrol.analysis.calibration.reference_seeds`."""


SEED_CANDIDATES: dict[str, range] = {"normal": range(0, 50), "extreme": range(100, 150)}
"""Seeds from which the reference series are chosen; disjoint, so the two kinds do not share
phases."""


def median_seed(values: dict[int, float]) -> int:
    """The median seed of ``values``: the seed ranked n // 2 (0-based) in ascending value.

    Ties: the smaller seed first.  For an odd count its value is the median; for an even
    count (50) it is the upper of the two middle seeds, which are equally near the median by
    construction -- a fixed rule rather than a floating-point tie-break.  How the reference
    series are chosen to be representative.

    Parameters
    ----------
    values : dict of int to float
        Seed -> value.

    Returns
    -------
    int
        The median seed.

    Raises
    ------
    ValueError
        If ``values`` is empty.
    """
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
    """Recompute reference series ``name`` ("normal", "extreme", "normal_turbine") from its seed.

    Parameters
    ----------
    name : {"normal", "extreme", "normal_turbine"}
        A key of :data:`REFERENCE`.

    Returns
    -------
    WindSeries
        The series, named ``name``, from :func:`synthesise` with the reference arguments.

    Raises
    ------
    ValueError
        If ``name`` is not a reference series.
    """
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
