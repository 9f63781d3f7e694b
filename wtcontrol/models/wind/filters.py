"""The cheap path of the IEC model: rotor and farm filters fitted to the coherent field's
admittances, and the filtering of a series through them.

Units: time [s], wind speed [m/s], frequency [Hz], lengths [m].
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import optimize, signal

from ._arguments import documented
from .series import WindDataError, WindSeries
from .turbulence import (
    DISC_POINTS,
    FARM_SPACING_D,
    HUB_HEIGHT,
    N_TURBINES,
    farm_admittance,
    rotor_admittance,
    rotor_radius,
)

__all__ = [
    "ROTOR_A",
    "ROTOR_B",
    "farm_average",
    "farm_filter_params",
    "farm_filter_tf",
    "rotor_average",
    "rotor_filter_params",
    "rotor_filter_tf",
]


ROTOR_A = 0.55
"""Shape constant a [-] of the rotor filter (the Sorensen, Hansen & Carlos Rosas 2002 form)."""
ROTOR_B = 1.3
"""Zero constant b [-] of the rotor filter form (kept from the earlier fit; the gain and time
scale are fitted, see :func:`rotor_filter_tf`)."""


#: the fits' arguments, documented once (the four fitted-filter functions share them)
_documented = documented({
    "v_mean": ("float", "Mean wind speed [m/s], > 0 (sets the time scales)."),
    "n_turbines": ("int, optional", "Number of turbines [-] in the row."),
    "spacing_m": ("float or None, optional",
                  "Hub spacing [m]; None: :data:`FARM_SPACING_D` rotor diameters."),
    "radius_m": ("float or None, optional", "Rotor radius [m]; None: :func:`rotor_radius`."),
    "n_disc": ("int, optional", "Points per rotor disc [-] of the fitted admittance."),
    "hub_height": ("float, optional", "Hub height [m]."),
})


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


@_documented
def rotor_filter_params(
    v_mean: float, radius_m: float | None = None, n_disc: int = DISC_POINTS,
    hub_height: float = HUB_HEIGHT,
) -> tuple[float, float]:
    """(k_r, tau_r [s]) of :func:`rotor_filter_tf`, fitted to :func:`rotor_admittance`.

    Least-squares fit of the log magnitude at 80 log-spaced frequencies 1/600 .. 0.5 Hz.

    Parameters
    ----------
    {parameters}

    Returns
    -------
    k_r : float
        Gain [-].
    tau_r : float
        Time scale [s].
    """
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


@_documented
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

    Parameters
    ----------
    {parameters}

    Returns
    -------
    num : numpy.ndarray
        Numerator coefficients in s, highest power first.
    den : numpy.ndarray
        Denominator coefficients in s, highest power first.

    Raises
    ------
    ValueError
        If ``v_mean`` or ``radius_m`` is not positive.
    """
    if v_mean <= 0 or (radius_m is not None and radius_m <= 0):
        raise ValueError(f"radius_m and v_mean must be positive, got {radius_m}, {v_mean}")
    k, tau = rotor_filter_params(v_mean, radius_m, n_disc, hub_height)
    return _rotor_num_den(k, tau, 1.0 / math.sqrt(n_disc))


@_documented
def farm_filter_params(
    v_mean: float,
    n_turbines: int = N_TURBINES,
    spacing_m: float | None = None,
    radius_m: float | None = None,
    n_disc: int = DISC_POINTS,
    hub_height: float = HUB_HEIGHT,
) -> tuple[float, float, float]:
    """(k_0, g, tau_f [s]) of :func:`farm_filter_tf`, fitted to the admittance ratio.

    Least-squares fit of the log magnitude of :func:`farm_admittance` /
    :func:`rotor_admittance` on the rotor fit's grid.

    Parameters
    ----------
    {parameters}

    Returns
    -------
    k_0 : float
        Gain at f = 0 [-].
    g : float
        Gain at high frequency [-].
    tau_f : float
        Time scale [s].
    """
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


@_documented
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

    Parameters
    ----------
    {parameters}

    Returns
    -------
    num : numpy.ndarray
        Numerator coefficients in s, highest power first.
    den : numpy.ndarray
        Denominator coefficients in s, highest power first.

    Raises
    ------
    ValueError
        If ``n_turbines`` < 1 or ``v_mean`` is not positive.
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

    Parameters
    ----------
    series : WindSeries
        Point (hub) wind, uniformly sampled.
    radius_m : float or None, optional
        Rotor radius [m].
    v_mean : float or None, optional
        Mean wind speed of the filter's time scale [m/s]; None: the series mean.

    Returns
    -------
    WindSeries
        The rotor-effective wind [m/s] at the same times.

    Raises
    ------
    WindDataError
        If the series is not uniformly sampled.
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
    """Farm-average wind from one rotor-effective series through :func:`farm_filter_tf`.

    The fluctuation about the series mean is filtered (from steady state at the first
    sample) and the mean added back.

    Parameters
    ----------
    series : WindSeries
        One rotor-effective wind, uniformly sampled.
    n_turbines : int, optional
        Number of turbines [-].
    spacing_m : float or None, optional
        Hub spacing [m]; None: :data:`FARM_SPACING_D` rotor diameters.
    v_mean : float or None, optional
        Mean wind speed of the filter's time scale [m/s]; None: the series mean.

    Returns
    -------
    WindSeries
        The farm-average wind [m/s] at the same times.

    Raises
    ------
    WindDataError
        If the series is not uniformly sampled.
    """
    dt = _require_uniform(series)
    vm = series.mean if v_mean is None else v_mean
    y = _apply_fluct(series.v, dt, series.mean, *farm_filter_tf(vm, n_turbines, spacing_m))
    src = f"{series.source}; farm_average(n_turbines={n_turbines}, v_mean={vm:g})"
    return WindSeries(series.t, y, series.name, src)
