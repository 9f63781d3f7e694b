"""The cheap path of the IEC model: rotor and farm filters fitted to the coherent field's
admittances, and the filtering of a series through them.

Units: time [s], wind speed [m/s], frequency [Hz], lengths [m].
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import optimize, signal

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
    """The fitted gain and time scale of :func:`rotor_filter_tf`.

    Least-squares fit (log magnitude, 80 log-spaced frequencies 1/600 .. 0.5 Hz) to
    :func:`~wtcontrol.models.wind.turbulence.rotor_admittance`; cached per process.

    Parameters
    ----------
    v_mean : float
        Mean wind speed [m/s].
    radius_m : float, optional
        Rotor radius [m] (default: the thesis turbine's).
    n_disc : int
        Points per rotor disc of the admittance.
    hub_height : float
        Hub height [m].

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


def rotor_filter_tf(
    v_mean: float, radius_m: float | None = None, n_disc: int = DISC_POINTS,
    hub_height: float = HUB_HEIGHT,
) -> tuple[np.ndarray, np.ndarray]:
    """Rotor filter (num, den) in s: point-wind fluctuation -> rotor-effective fluctuation.

    ::

        u_point --> [ k_r (sqrt2 + b tau s)/((sqrt2 + a tau s)(1 + b tau s/sqrt a)) + 1/sqrt n ] --> u_rotor

    The Sorensen et al. (2002) rational form (a = :data:`ROTOR_A`, b = :data:`ROTOR_B`) with
    its gain k_r and time scale tau fitted to the admittance of the coherent field's rotor
    average (IEC coherence over n = ``n_disc`` points, :func:`rotor_filter_params`); the
    constant 1/sqrt n is that admittance's high-frequency limit (n independent points).  It
    acts on the fluctuation about the mean (k_r < 1: the IEC coherence is below 1 even at
    f = 0); :func:`rotor_average` adds the mean back.

    Parameters
    ----------
    v_mean : float
        Mean wind speed [m/s].
    radius_m : float, optional
        Rotor radius [m] (default: the thesis turbine's).
    n_disc : int
        Points per rotor disc.
    hub_height : float
        Hub height [m].

    Returns
    -------
    num : numpy.ndarray
        Numerator polynomial coefficients in s, highest power first.
    den : numpy.ndarray
        Denominator polynomial coefficients in s, highest power first.

    Raises
    ------
    ValueError
        If ``v_mean`` or ``radius_m`` is not positive.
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
    """The fitted constants of :func:`farm_filter_tf`.

    Least-squares fit (log magnitude, the rotor filter's frequency grid) to the farm/rotor
    admittance ratio of the IEC field; cached per process.

    Parameters
    ----------
    v_mean : float
        Mean wind speed [m/s].
    n_turbines : int
        Turbines of the row.
    spacing_m : float, optional
        Distance between neighbouring turbines [m] (default: ``FARM_SPACING_D`` rotor
        diameters).
    radius_m : float, optional
        Rotor radius [m] (default: the thesis turbine's).
    n_disc : int
        Points per rotor disc.
    hub_height : float
        Hub height [m].

    Returns
    -------
    k_0 : float
        Gain at f = 0 [-].
    g : float
        High-frequency gain [-].
    tau_f : float
        Time constant [s].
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
    v_mean : float
        Mean wind speed [m/s].
    n_turbines : int
        Turbines of the row.
    spacing_m : float, optional
        Distance between neighbouring turbines [m] (default: ``FARM_SPACING_D`` rotor
        diameters).
    radius_m : float, optional
        Rotor radius [m] (default: the thesis turbine's).
    n_disc : int
        Points per rotor disc.
    hub_height : float
        Hub height [m].

    Returns
    -------
    num : numpy.ndarray
        Numerator polynomial coefficients in s, highest power first.
    den : numpy.ndarray
        Denominator polynomial coefficients in s, highest power first.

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

    The fluctuation about the series mean is filtered, the filter started in steady state at
    the first sample.

    Parameters
    ----------
    series : WindSeries
        A uniformly sampled point series.
    radius_m : float, optional
        Rotor radius [m] (default: the thesis turbine's).
    v_mean : float, optional
        Mean wind speed [m/s] that sets the filter's time scale (default: the series mean).

    Returns
    -------
    WindSeries
        The same times, the rotor-effective wind [m/s]; its ``source`` names the filter.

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

    Parameters
    ----------
    series : WindSeries
        A uniformly sampled rotor-effective series.
    n_turbines : int
        Turbines of the farm.
    spacing_m : float, optional
        Distance between neighbouring turbines [m] (default: ``FARM_SPACING_D`` rotor
        diameters).
    v_mean : float, optional
        Mean wind speed [m/s] that sets the filter's time scale (default: the series mean).

    Returns
    -------
    WindSeries
        The same times, the farm-average wind [m/s]; its ``source`` names the filter.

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
