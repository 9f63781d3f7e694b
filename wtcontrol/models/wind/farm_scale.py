"""The farm-scale wind model: the wind every turbine of a farm sees, coherent over the farm.

The IEC 61400-1 coherence (:func:`wtcontrol.models.wind.iec_coherence`) is a rotor-scale model: its
``0.12 d / L_c`` term keeps the coherence of two points d apart below exp(-1.44 d / L_c) even
as f -> 0 (0.14 at 466 m), so over a farm the slow fluctuations average out as if the
turbines were independent.  Models made for farm power fluctuations and validated on
measured 1-s farm data (Horns Rev, Nysted) instead let the coherence between turbines tend
to 1 as f -> 0, decaying with f d / V, faster across the wind than along it, with the
advection delay between turbines one behind the other, and add a low-frequency spectrum to
Kaimal's for the time scales of minutes to hours:

    P. Sorensen, N. A. Cutululis, A. Vigueras-Rodriguez, H. Madsen, P. Pinson, L. E. Jensen,
    J. Hjerrild, M. Donovan, "Modelling of power fluctuations from large offshore wind
    farms", Wind Energy 11 (2008) 29-43 (below: Sorensen 2008);
    W. Schlez, D. Infield, "Horizontal, two point coherence for separations greater than the
    measurement height", Boundary-Layer Meteorol. 87 (1998) 459-480 (the decay factors
    Sorensen 2008 uses);
    A. Vigueras-Rodriguez, P. Sorensen, A. Viedma, M. H. Donovan, E. Gomez Lazaro, "Spectral
    coherence model for power fluctuations in a wind farm", J. Wind Eng. Ind. Aerodyn. 102
    (2012) 14-21 (the same structure refitted on Nysted).

The model here (every number below with its unit and source):

point spectrum  S(f) = S_Kaimal(f) + S_LF(f) at the hub [m^2/s^2/Hz]:
    S_Kaimal  :func:`wtcontrol.models.wind.kaimal_psd` (IEC 61400-1 Annex B);
    S_LF      :func:`lf_psd`, Sorensen 2008's low-frequency term
              A_LF^2 (z_i / V) / ((z_i f / V)^(5/3) (1 + 100 z_i f / V)), its level A_LF
              set so that below ~V / (100 z_i) it continues Kaimal's inertial-range law
              (see :data:`LF_LEVEL`);
    the sum scaled so that its expected variance in a 10-min window (the window mean
    removed) is sigma_1^2: IEC 61400-1's sigma_1 is a 10-min standard deviation, so the
    turbulence intensity is the IEC model's and the low-frequency term moves variance from
    fast to slow fluctuations rather than adding to it.
rotor           each turbine's rotor-effective wind is the point wind through the rotor
                admittance :func:`wtcontrol.models.wind.rotor_admittance` (the disc average of the
                IEC coherence: the rotor scale, where the IEC model applies), the same for
                both models.
coherence       between turbines i and j, d_ij apart, at the angle alpha_ij between the mean
                wind and the line joining them (Sorensen 2008; Schlez & Infield 1998)::

                    gamma_ij(f) = exp(-A_ij f d_ij / V) exp(-i 2 pi f dx_ij / V)
                    A_ij = sqrt((A_long cos alpha_ij)^2 + (A_lat sin alpha_ij)^2)

                -> 1 as f -> 0; dx_ij / V the advection delay of a turbine behind another
                (Taylor's frozen turbulence).  A_long, A_lat: :func:`decay_factors`.
layout          :func:`layout_xy`: ``"compact"`` (the default, rows of 5 across the wind,
                4 rows deep, 7 D apart both ways: Horns Rev 1's regular 7 D grid) or
                ``"row"`` (one row across the wind, 5 D apart: the layout the IEC model
                is used on).
record          each seed's field is synthesised over :data:`RECORD_S` (one hour, the
                upper time scale the low-frequency term is for) and the first ``duration``
                seconds are kept, shifted so that the farm mean over them is the kind's
                mean: the slower fluctuations appear as trends within the window.

The full field (:func:`farm_field`, every turbine's rotor-effective wind) drives the
individual farm and, through its mean, the aggregated one.  For the aggregated farm alone one
series per seed suffices (:func:`farm_average_direct`): its spectrum is the rotor spectrum
times the mean of Re gamma_ij over all pairs (:func:`farm_average_psd`); both agree in
distribution (tested), not sample by sample.

Units: time [s], speed [m/s], frequency [Hz], lengths [m].
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ...core.params import ParameterError
from ._arguments import documented
from .turbulence import (
    NORMAL_TURBULENCE,
    CoherentWind,
    kaimal_length_scale,
    kaimal_psd,
    rotor_admittance,
    rotor_radius,
)

__all__ = [
    "A_LAT_COEF",
    "A_LONG_COEF",
    "COMPACT_PER_ROW",
    "COMPACT_SPACING_D",
    "DECAY_SCALE_RANGE",
    "DEFAULT_MODEL",
    "LAYOUTS",
    "LF_LEVEL",
    "LF_LEVEL_RANGE",
    "RECORD_S",
    "ROW_SPACING_D",
    "WIND_MODELS",
    "WindModelError",
    "Z_I",
    "check_model",
    "coherence",
    "decay_factors",
    "default_model",
    "describe",
    "farm_average_direct",
    "farm_average_psd",
    "farm_field",
    "layout_xy",
    "lf_amplitude",
    "lf_psd",
    "point_psd",
    "resolve",
    "rotor_psd",
    "spectral_slope",
]

WIND_MODELS = ("farm-scale", "iec")
"""Wind models of the farm: ``"farm-scale"`` (this module) and ``"iec"`` (IEC 61400-1 Kaimal
spectra and coherence over 12 points per rotor disc, pyconturb:
:func:`wtcontrol.models.wind.coherent_field`; one row across the wind only)."""

LAYOUTS = ("compact", "row")
"""Farm layouts of :func:`layout_xy`."""

COMPACT_PER_ROW = 5
"""Turbines per row of the compact layout [-] (rows across the wind; 20 turbines: 4 rows).
Chosen: rows of 4-5 turbines are what a 20-turbine farm has (a square-ish block)."""
COMPACT_SPACING_D = 7.0
"""Spacing of the compact layout within and between rows [rotor diameters]: Horns Rev 1's
regular grid (80 Vestas V80 on 560 m = 7 D both ways; the farm of Sorensen 2008)."""
ROW_SPACING_D = 5.0
"""Spacing of the one-row layout [rotor diameters] (:data:`wtcontrol.models.wind.FARM_SPACING_D`)."""

A_LONG_COEF = 15.0
"""Longitudinal decay factor A_long = 15 sigma_u / V [-]: Schlez & Infield (1998), the
(15 +/- 5) sigma_u / V that Sorensen 2008 takes for turbines one behind the other."""
A_LAT_COEF = 17.5
"""Lateral decay factor A_lat = 17.5 (m/s)^-1 sigma_u [-]: Schlez & Infield (1998), the
(17.5 +/- 5) (m/s)^-1 sigma_u that Sorensen 2008 takes for turbines side by side."""
DECAY_SCALE_RANGE = (2.0 / 3.0, 4.0 / 3.0)
"""Range of the decay-factor scale [-] (both factors times it): Schlez & Infield's +/- 5 on
15 (x0.67-1.33) and on 17.5 (x0.71-1.29)."""

Z_I = 1000.0
"""Length scale z_i [m] of the low-frequency term (Sorensen 2008: a boundary-layer height).
Chosen: 1 km, the order of the height of the atmospheric boundary layer; sets where the
low-frequency term hands over to Kaimal's (f ~ V / (100 z_i) and above it falls as f^-8/3)."""
LF_LEVEL = 1.0
"""Level of the low-frequency term [-]: A_LF as a multiple of the amplitude with which the
term, below f ~ V / (100 z_i), equals the continuation of Kaimal's inertial-range law
sigma^2 4 (L/V) (6 f L / V)^(-5/3) (:func:`lf_amplitude`).  Chosen: 1 -- the measured power
spectrum of wind farms follows f^-5/3 from 30 s to days (J. Apt, "The spectrum of power from
wind turbines", J. Power Sources 169 (2007) 369-374), Kaimal's alone flattens below
~V / (6 L) (4 min); Sorensen 2008's fitted alpha_LF, beta_LF are not used.  0 is Kaimal only."""
LF_LEVEL_RANGE = (0.0, 1.5)
"""Range of the low-frequency level [-] for the robustness map: none (Kaimal only) to 1.5 x
the continuation (chosen around the nominal 1)."""
RECORD_S = 3600.0
"""Length of the synthesised record [s] of which the run's window is the start: one hour,
the long end of the low-frequency term's "minutes to hours" (Sorensen 2008).  Chosen."""
WINDOW_S = 600.0
"""Window [s] over which the Kaimal part's variance is sigma_1^2 (IEC 61400-1: a 10-min
standard deviation)."""


class WindModelError(ParameterError):
    """A bad farm-wind setting; the message names the setting and what is allowed.

    Raised for an unknown model or layout, a decay factor <= 0, a negative low-frequency
    level.
    """


# ------------------------------------------------------------------------------------------
# Settings
# ------------------------------------------------------------------------------------------
def check_model(model: Any, where: str = "wind") -> str:
    """``model`` if it is one of :data:`WIND_MODELS`, else :class:`WindModelError`.

    Parameters
    ----------
    model : Any
        The wind model's name.
    where : str, optional
        Where the setting comes from, for the message.

    Returns
    -------
    str
        ``model``.

    Raises
    ------
    WindModelError
        If ``model`` is not one of :data:`WIND_MODELS`.
    """
    if not isinstance(model, str) or model not in WIND_MODELS:
        raise WindModelError(f"{where}: unknown wind model {model!r}; allowed "
                             f"{list(WIND_MODELS)}")
    return model


def resolve(model: Any, layout: Any = None, decay_scale: Any = None, lf_level: Any = None,
            where: str = "wind") -> dict[str, Any]:
    """The checked farm-wind settings, with their defaults filled in.

    IEC takes the row only and neither scale (its coherence has no decay factor of ours and
    no low-frequency term).

    Parameters
    ----------
    model : Any
        The wind model, one of :data:`WIND_MODELS`.
    layout : Any, optional
        One of :data:`LAYOUTS`; None: ``"compact"`` for the farm-scale model, ``"row"`` for
        IEC.
    decay_scale : Any, optional
        Scale on the decay factors [-], > 0; None: 1 (farm-scale only).
    lf_level : Any, optional
        Low-frequency level [-], >= 0; None: :data:`LF_LEVEL` (farm-scale only).
    where : str, optional
        Where the settings come from, for the message.

    Returns
    -------
    dict
        ``model`` and ``layout``; for the farm-scale model also ``decay_scale`` and
        ``lf_level`` (floats).

    Raises
    ------
    WindModelError
        If a setting is unknown or out of range, or the IEC model gets a layout other than
        ``"row"`` or a farm-scale setting.
    """
    model = check_model(model, where)
    if layout is None:
        layout = "compact" if model == "farm-scale" else "row"
    if not isinstance(layout, str) or layout not in LAYOUTS:
        raise WindModelError(f"{where}: unknown layout {layout!r}; allowed {list(LAYOUTS)}")
    if model == "iec":
        if layout != "row":
            raise WindModelError(f"{where}: the IEC coherence is a model of separations "
                                 "across the wind (IEC 61400-1 Annex B): layout 'row' only; "
                                 f"layout {layout!r} needs model = 'farm-scale'")
        for name, v in (("decay_scale", decay_scale), ("lf_level", lf_level)):
            if v is not None:
                raise WindModelError(f"{where}: {name} belongs to the farm-scale model, not "
                                     "model = 'iec'")
        return {"model": model, "layout": layout}
    ds = 1.0 if decay_scale is None else decay_scale
    lf = LF_LEVEL if lf_level is None else lf_level
    if isinstance(ds, bool) or not isinstance(ds, (int, float)) or not (math.isfinite(ds)
                                                                        and ds > 0):
        raise WindModelError(f"{where}: decay_scale = {decay_scale!r}: the coherence decay "
                             "factors must be > 0 (a factor <= 0 makes the coherence grow "
                             "with distance)")
    if isinstance(lf, bool) or not isinstance(lf, (int, float)) or not (math.isfinite(lf)
                                                                        and lf >= 0):
        raise WindModelError(f"{where}: lf_level = {lf_level!r}: the low-frequency level "
                             "must be a number >= 0")
    return {"model": model, "layout": layout, "decay_scale": float(ds), "lf_level": float(lf)}


def _diameter(radius_m: float | None) -> float:
    return 2.0 * (rotor_radius() if radius_m is None else float(radius_m))


def layout_xy(layout: str = "compact", n_turbines: int = 20, spacing_m: float | None = None,
              radius_m: float | None = None) -> np.ndarray:
    """Hub positions (x along the mean wind, y across it) [m] of the farm's turbines.

    ``"compact"``: rows of :data:`COMPACT_PER_ROW` across the wind, one behind the other,
    ``spacing_m`` apart within and between rows (default :data:`COMPACT_SPACING_D` rotor
    diameters, 653 m: 2.6 km across, 2.0 km deep for 20 turbines).  ``"row"``: one row
    across the wind (x = 0), default :data:`ROW_SPACING_D` diameters apart (8.9 km long).

    Parameters
    ----------
    layout : {"compact", "row"}, optional
        The layout.
    n_turbines : int, optional
        Number of turbines [-], >= 1.
    spacing_m : float or None, optional
        Hub spacing [m]; None: the layout's default in rotor diameters.
    radius_m : float or None, optional
        Rotor radius [m]; None: :func:`wtcontrol.models.wind.rotor_radius`.

    Returns
    -------
    numpy.ndarray
        Hub positions, shape (n_turbines, 2): x [m], y [m].

    Raises
    ------
    WindModelError
        If ``n_turbines`` is not a positive integer, the layout is unknown or the spacing is
        not positive.
    """
    if isinstance(n_turbines, bool) or not isinstance(n_turbines, (int, np.integer)) \
            or n_turbines < 1:
        raise WindModelError(f"n_turbines must be a positive integer, got {n_turbines!r}")
    if layout not in LAYOUTS:
        raise WindModelError(f"unknown layout {layout!r}; allowed {list(LAYOUTS)}")
    d = _diameter(radius_m)
    default = COMPACT_SPACING_D if layout == "compact" else ROW_SPACING_D
    s = default * d if spacing_m is None else float(spacing_m)
    if not (math.isfinite(s) and s > 0):
        raise WindModelError(f"spacing_m must be positive, got {spacing_m!r}")
    k = np.arange(int(n_turbines))
    if layout == "row":
        return np.column_stack([np.zeros(k.size), s * k])
    return np.column_stack([s * (k // COMPACT_PER_ROW), s * (k % COMPACT_PER_ROW)])


# ------------------------------------------------------------------------------------------
# Spectra and coherence
# ------------------------------------------------------------------------------------------
def decay_factors(v_mean: float, sigma: float, decay_scale: float = 1.0) -> tuple[float, float]:
    """The coherence decay factors (A_long, A_lat) [-] of Schlez & Infield (1998).

    15 sigma_u / V and 17.5 (m/s)^-1 sigma_u (:data:`A_LONG_COEF`, :data:`A_LAT_COEF`), both
    times ``decay_scale``.

    Parameters
    ----------
    v_mean : float
        Mean wind speed [m/s], > 0.
    sigma : float
        Standard deviation of the wind sigma_u [m/s], > 0.
    decay_scale : float, optional
        Scale on both factors [-], > 0.

    Returns
    -------
    tuple of float
        (A_long, A_lat) [-].

    Raises
    ------
    WindModelError
        If ``v_mean``, ``sigma`` or ``decay_scale`` is not positive.
    """
    if not (v_mean > 0 and sigma > 0):
        raise WindModelError(f"decay factors need v_mean > 0 and sigma > 0, got {v_mean}, "
                             f"{sigma}")
    if not decay_scale > 0:
        raise WindModelError(f"decay_scale = {decay_scale!r}: must be > 0")
    return (decay_scale * A_LONG_COEF * sigma / v_mean, decay_scale * A_LAT_COEF * sigma)


def coherence(f: np.ndarray, dx: np.ndarray, dy: np.ndarray, v_mean: float, sigma: float,
              decay_scale: float = 1.0) -> np.ndarray:
    """Complex coherence gamma(f) [-] of the wind at two hubs (Sorensen 2008).

    The hubs are dx [m] apart along the wind and dy [m] across it (module docstring; ``f``,
    ``dx``, ``dy`` broadcast).  Its modulus exp(-A f d / V) tends to 1 as f -> 0; its phase
    is the advection delay dx / V.

    Parameters
    ----------
    f : array_like
        Frequencies [Hz].
    dx : array_like
        Separations along the wind [m].
    dy : array_like
        Separations across the wind [m].
    v_mean : float
        Mean wind speed [m/s].
    sigma : float
        Standard deviation of the wind [m/s] (sets the decay factors).
    decay_scale : float, optional
        Scale on the decay factors [-].

    Returns
    -------
    numpy.ndarray
        The coherence gamma [-], complex, the broadcast shape of ``f``, ``dx``, ``dy``.
    """
    a_long, a_lat = decay_factors(v_mean, sigma, decay_scale)
    f = np.asarray(f, dtype=float)
    dx = np.asarray(dx, dtype=float)
    dy = np.asarray(dy, dtype=float)
    mod = np.exp(-f * np.hypot(a_long * dx, a_lat * dy) / v_mean)
    return mod * np.exp(-2j * np.pi * f * dx / v_mean)


def lf_amplitude(v_mean: float, sigma: float, lf_level: float = LF_LEVEL,
                 hub_height: float = 80.0) -> float:
    """A_LF [m/s] of :func:`lf_psd`.

    ``lf_level`` times the amplitude with which the low-frequency term's f^-5/3 range
    (f << V / (100 z_i)) equals Kaimal's inertial-range law sigma^2 4 (L/V) (6 f L/V)^-5/3,
    i.e. A^2 = 4 sigma^2 6^(-5/3) (z_i / L)^(2/3).

    Parameters
    ----------
    v_mean : float
        Mean wind speed [m/s] (the amplitude does not depend on it).
    sigma : float
        Standard deviation of the wind [m/s].
    lf_level : float, optional
        Level of the low-frequency term [-].
    hub_height : float, optional
        Hub height [m] (sets L).

    Returns
    -------
    float
        A_LF [m/s].
    """
    lu = kaimal_length_scale(hub_height)
    return float(lf_level) * math.sqrt(4.0 * sigma**2 * 6.0 ** (-5.0 / 3.0)
                                       * (Z_I / lu) ** (2.0 / 3.0))


def lf_psd(f: np.ndarray, v_mean: float, sigma: float, lf_level: float = LF_LEVEL,
           hub_height: float = 80.0) -> np.ndarray:
    """Low-frequency spectrum [m^2/s^2/Hz] (Sorensen 2008's term added to Kaimal's).

    ::

        S_LF(f) = A_LF^2 (z_i / V) / ((z_i f / V)^(5/3) (1 + 100 z_i f / V))

    with A_LF from :func:`lf_amplitude` and z_i = :data:`Z_I`.  f > 0.

    Parameters
    ----------
    f : array_like
        Frequencies [Hz], > 0.
    v_mean : float
        Mean wind speed [m/s].
    sigma : float
        Standard deviation of the wind [m/s].
    lf_level : float, optional
        Level of the low-frequency term [-].
    hub_height : float, optional
        Hub height [m].

    Returns
    -------
    numpy.ndarray
        S_LF(f) [m^2/s^2/Hz].
    """
    f = np.asarray(f, dtype=float)
    a = lf_amplitude(v_mean, sigma, lf_level, hub_height)
    x = Z_I * f / v_mean
    with np.errstate(divide="ignore"):
        return a**2 * (Z_I / v_mean) / (x ** (5.0 / 3.0) * (1.0 + 100.0 * x))


def _kaimal_scale(v_mean: float, hub_height: float, lines: np.ndarray, df: float,
                  lf_level: float = LF_LEVEL) -> float:
    """Factor on the unit-sigma point spectrum (Kaimal + low-frequency term) that makes its
    expected variance in a :data:`WINDOW_S` window (its mean removed: weight
    1 - sinc^2(f T)) equal 1, over the record's ``lines``: the point wind's 10-min standard
    deviation is then sigma_1 (IEC 61400-1's sigma_1 is a 10-min standard deviation),
    whatever share the low-frequency term takes of it."""
    s = point_psd(lines, v_mean, 1.0, lf_level, hub_height)
    w = 1.0 - np.sinc(lines * WINDOW_S) ** 2
    return 1.0 / float(np.sum(s * w) * df)


def point_psd(f: np.ndarray, v_mean: float, sigma: float, lf_level: float = LF_LEVEL,
              hub_height: float = 80.0, kaimal_scale: float = 1.0) -> np.ndarray:
    """The point spectrum ``kaimal_scale`` (S_Kaimal + S_LF) [m^2/s^2/Hz] at the hub.

    The scale is the record's 10-min normalisation (:func:`farm_field`).

    Parameters
    ----------
    f : array_like
        Frequencies [Hz].
    v_mean : float
        Mean wind speed [m/s].
    sigma : float
        Standard deviation of the wind [m/s].
    lf_level : float, optional
        Level of the low-frequency term [-]; 0: Kaimal only.
    hub_height : float, optional
        Hub height [m].
    kaimal_scale : float, optional
        Factor on the sum [-].

    Returns
    -------
    numpy.ndarray
        S(f) [m^2/s^2/Hz].
    """
    f = np.asarray(f, dtype=float)
    s = kaimal_psd(f, sigma, v_mean, kaimal_length_scale(hub_height))
    if lf_level > 0:
        s = s + lf_psd(f, v_mean, sigma, lf_level, hub_height)
    return kaimal_scale * s


def rotor_psd(f: np.ndarray, v_mean: float, sigma: float, lf_level: float = LF_LEVEL,
              radius_m: float | None = None, hub_height: float = 80.0,
              kaimal_scale: float = 1.0) -> np.ndarray:
    """One rotor's spectrum |F_r|^2 S [m^2/s^2/Hz].

    |F_r|: :func:`wtcontrol.models.wind.rotor_admittance`; S: :func:`point_psd`.

    Parameters
    ----------
    f : array_like
        Frequencies [Hz].
    v_mean : float
        Mean wind speed [m/s].
    sigma : float
        Standard deviation of the wind [m/s].
    lf_level : float, optional
        Level of the low-frequency term [-].
    radius_m : float or None, optional
        Rotor radius [m]; None: :func:`wtcontrol.models.wind.rotor_radius`.
    hub_height : float, optional
        Hub height [m].
    kaimal_scale : float, optional
        Factor on the point spectrum [-].

    Returns
    -------
    numpy.ndarray
        The rotor spectrum [m^2/s^2/Hz].
    """
    return (rotor_admittance(f, v_mean, radius_m, hub_height=hub_height) ** 2
            * point_psd(f, v_mean, sigma, lf_level, hub_height, kaimal_scale))


def _mean_coherence(f: np.ndarray, xy: np.ndarray, v_mean: float, sigma: float,
                    decay_scale: float) -> np.ndarray:
    """(1/N^2) sum_ij Re gamma_ij(f) [-]: the farm average's share of a rotor's spectrum
    (a few in-process entries kept: the direct series asks for the same lines every seed)."""
    f = np.atleast_1d(np.asarray(f, dtype=float))
    key = ("mean", xy.tobytes(), float(v_mean), round(float(sigma), 12), float(decay_scale),
           f.tobytes())
    hit = _SQRT_CACHE.get(key)
    if hit is not None:
        return hit
    dx = xy[:, 0][:, None] - xy[:, 0][None, :]
    dy = xy[:, 1][:, None] - xy[:, 1][None, :]
    f = np.atleast_1d(np.asarray(f, dtype=float))
    out = np.empty(f.size)
    for k0 in range(0, f.size, 256):  # chunks: N^2 per frequency
        g = coherence(f[k0:k0 + 256, None, None], dx, dy, v_mean, sigma, decay_scale)
        out[k0:k0 + 256] = g.real.mean(axis=(1, 2))
    _remember(key, out)
    return out


def farm_average_psd(f: np.ndarray, v_mean: float, sigma: float, *, layout: str = "compact",
                     n_turbines: int = 20, spacing_m: float | None = None,
                     radius_m: float | None = None, decay_scale: float = 1.0,
                     lf_level: float = LF_LEVEL, hub_height: float = 80.0,
                     kaimal_scale: float = 1.0) -> np.ndarray:
    """Spectrum of the farm-average wind [m^2/s^2/Hz].

    :func:`rotor_psd` times the mean of Re gamma_ij over every pair of the layout (i = j
    included).

    Parameters
    ----------
    f : array_like
        Frequencies [Hz].
    v_mean : float
        Mean wind speed [m/s].
    sigma : float
        Standard deviation of the wind [m/s].
    layout : {"compact", "row"}, optional
        Farm layout (:func:`layout_xy`).
    n_turbines : int, optional
        Number of turbines [-].
    spacing_m : float or None, optional
        Hub spacing [m]; None: the layout's default (:func:`layout_xy`).
    radius_m : float or None, optional
        Rotor radius [m]; None: :func:`wtcontrol.models.wind.rotor_radius`.
    decay_scale : float, optional
        Scale on both coherence decay factors [-] (:func:`decay_factors`).
    lf_level : float, optional
        Level of the low-frequency term [-] (:data:`LF_LEVEL`).
    hub_height : float, optional
        Hub height [m].
    kaimal_scale : float, optional
        Factor on the point spectrum [-].

    Returns
    -------
    numpy.ndarray
        The farm-average spectrum [m^2/s^2/Hz].
    """
    xy = layout_xy(layout, n_turbines, spacing_m, radius_m)
    return (rotor_psd(f, v_mean, sigma, lf_level, radius_m, hub_height, kaimal_scale)
            * _mean_coherence(f, xy, v_mean, sigma, decay_scale))


# ------------------------------------------------------------------------------------------
# Synthesis
# ------------------------------------------------------------------------------------------
#: the synthesis's arguments, documented once (:func:`farm_field`, :func:`farm_average_direct`)
_documented = documented({
    "v_mean": ("float", "Mean wind speed over the window [m/s]."),
    "sigma": ("float",
              "Standard deviation of the point wind over 10 min [m/s] (IEC sigma_1)."),
    "duration": ("float", "Length of the kept window [s], > 0."),
    "dt": ("float", "Sample step [s], > 0."),
    "seed": ("int", "Seed of ``numpy.random.default_rng``."),
    "layout": ('{"compact", "row"}, optional', "Farm layout (:func:`layout_xy`)."),
    "n_turbines": ("int, optional", "Number of turbines [-]."),
    "spacing_m": ("float or None, optional",
                  "Hub spacing [m]; None: the layout's default (:func:`layout_xy`)."),
    "radius_m": ("float or None, optional",
                 "Rotor radius [m]; None: :func:`wtcontrol.models.wind.rotor_radius`."),
    "decay_scale": ("float, optional",
                    "Scale on both coherence decay factors [-] (:func:`decay_factors`)."),
    "lf_level": ("float, optional", "Level of the low-frequency term [-] (:data:`LF_LEVEL`)."),
    "hub_height": ("float, optional", "Hub height [m]."),
})


def _record(duration: float, dt: float) -> tuple[int, int, np.ndarray, float]:
    if not (duration > 0 and dt > 0):
        raise WindModelError(f"duration and dt must be positive, got {duration}, {dt}")
    n_out = int(round(duration / dt)) + 1
    n_rec = max(n_out, int(round(RECORD_S / dt)))
    df = 1.0 / (n_rec * dt)
    k = np.arange(1, n_rec // 2 + 1)
    if n_rec % 2 == 0:
        k = k[:-1]  # no Nyquist line: its phase cannot be random
    return n_out, n_rec, k, df


_SQRT_CACHE: dict[tuple, np.ndarray] = {}


def _coherence_sqrt(lines: np.ndarray, xy: np.ndarray, v_mean: float, sigma: float,
                    decay_scale: float) -> np.ndarray:
    """Per frequency line the principal square root L (L = L^T, L L = |gamma|) of the real
    coherence matrix, from its eigendecomposition (so that the rank-one limit f -> 0 needs no
    jitter); seed-independent, kept per geometry (a few in-process entries).

    The principal root is unique, whichever eigenvectors LAPACK returns: the coherence
    matrix has clusters of nearly equal eigenvalues (it tends to the identity at high
    frequency, and a symmetric layout repeats eigenvalues), within which the eigenvectors
    are an arbitrary basis that differs between BLAS builds and CPUs.  A root V sqrt(w)
    alone would carry that basis into the field, so that one seed gave different series on
    different machines; V sqrt(w) V^T does not."""
    key = (xy.tobytes(), float(v_mean), round(float(sigma), 12), float(decay_scale),
           lines.size, float(lines[0]))
    hit = _SQRT_CACHE.get(key)
    if hit is not None:
        return hit
    a_long, a_lat = decay_factors(v_mean, sigma, decay_scale)
    dx = xy[:, 0][:, None] - xy[:, 0][None, :]
    dy = xy[:, 1][:, None] - xy[:, 1][None, :]
    dist = np.hypot(a_long * dx, a_lat * dy) / v_mean
    g = np.exp(-lines[:, None, None] * dist[None, :, :])
    w, vecs = np.linalg.eigh(g)
    root = (vecs * np.sqrt(np.clip(w, 0.0, None))[:, None, :]) @ np.swapaxes(vecs, 1, 2)
    _remember(key, root)
    return root


def _remember(key: tuple, value: np.ndarray) -> None:
    if len(_SQRT_CACHE) >= 8:
        _SQRT_CACHE.pop(next(iter(_SQRT_CACHE)))
    _SQRT_CACHE[key] = value


_LINES_CACHE: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}


def _line_factors(lines: np.ndarray, df: float, xy: np.ndarray, v_mean: float, sigma: float,
                  lf_level: float, radius_m: float | None, hub_height: float,
                  kaimal_scale: float) -> tuple[np.ndarray, np.ndarray]:
    """Per frequency line the rotor amplitude sqrt(2 S_r(f_k) df) and each turbine's
    advection delay exp(-i 2 pi f_k x_i / V) of :func:`farm_field`: seed-independent, kept
    per geometry and spectrum (a few in-process entries, read-only; the same numbers as
    computed afresh, bit for bit: the same expressions on the same arguments).  About a
    third of a seed's synthesis: every seed of a robustness-map point shares them."""
    key = (xy.tobytes(), float(v_mean), float(sigma), float(lf_level),
           None if radius_m is None else float(radius_m), float(hub_height),
           float(kaimal_scale), float(df), lines.size, float(lines[0]))
    hit = _LINES_CACHE.get(key)
    if hit is not None:
        return hit
    amp = np.sqrt(2.0 * rotor_psd(lines, v_mean, sigma, lf_level, radius_m, hub_height,
                                  kaimal_scale) * df)
    delay = np.exp(-2j * np.pi * lines[:, None] * xy[None, :, 0] / v_mean)
    amp.setflags(write=False)
    delay.setflags(write=False)
    if len(_LINES_CACHE) >= 8:
        _LINES_CACHE.pop(next(iter(_LINES_CACHE)))
    _LINES_CACHE[key] = (amp, delay)
    return amp, delay


def _window(u: np.ndarray, n_out: int) -> np.ndarray:
    """The record's first ``n_out`` samples, shifted so the farm mean over them is 0."""
    w = u[:n_out]
    return w - (w.mean() if w.ndim == 1 else w.mean(axis=1).mean())


def _synthesis(v_mean: float, duration: float, dt: float, layout, decay_scale, lf_level,
               hub_height: float) -> tuple[dict[str, Any], int, int, np.ndarray, float, float]:
    """What both syntheses start from: the resolved settings (:func:`resolve`), the record
    (:func:`_record`: n_out, n_rec, the lines' indices k and df [Hz]) and the Kaimal scale
    over its lines."""
    st = resolve("farm-scale", layout, decay_scale, lf_level)
    n_out, n_rec, k, df = _record(duration, dt)
    return st, n_out, n_rec, k, df, _kaimal_scale(v_mean, hub_height, k * df, df,
                                                  st["lf_level"])


def _windowed(spec: np.ndarray, n_rec: int, n_out: int, dt: float,
              v_mean: float) -> tuple[np.ndarray, np.ndarray]:
    """(t [s], wind [m/s]) of a record's one-sided spectrum (lines along axis 0): its first
    ``n_out`` samples, their farm mean ``v_mean``, rounded to 1e-9 m/s."""
    u = _window(np.fft.irfft(spec, n=n_rec, axis=0), n_out)
    return np.arange(n_out) * dt, np.round(float(v_mean) + u, 9)


@_documented
def farm_field(v_mean: float, sigma: float, duration: float, dt: float, seed: int, *,
               layout: str = "compact", n_turbines: int = 20, spacing_m: float | None = None,
               radius_m: float | None = None, decay_scale: float = 1.0,
               lf_level: float = LF_LEVEL, hub_height: float = 80.0):
    """Every turbine's rotor-effective wind [m/s] for one seed.

    A :class:`wtcontrol.models.wind.CoherentWind` (``rotor[:, i]`` turbine i of
    :func:`layout_xy`, ``farm`` their mean).

    Spectral synthesis over a :data:`RECORD_S` record: at each Fourier line f_k the turbines'
    complex amplitudes are sqrt(2 S_r(f_k) df) D_k L_k xi_k -- S_r :func:`rotor_psd`, L_k a
    square root of the real coherence exp(-A_ij f d_ij / V), D_k = diag(exp(-i 2 pi f_k x_i /
    V)) the advection delays, xi_k unit phasors with phases uniform on [0, 2 pi) from
    ``numpy.random.default_rng(seed)`` -- so that the cross-spectrum is S_r gamma_ij; then the
    first ``duration`` s (t = 0, dt, ...), shifted so that the farm mean over them is
    ``v_mean``.  ~4 ms a seed after the first of a geometry (~40 ms: the coherence roots
    and the lines' amplitudes and delays, ``_line_factors``).

    Parameters
    ----------
    {parameters}

    Returns
    -------
    CoherentWind
        The turbines' winds [m/s] at t = 0, dt, ... [s].

    Raises
    ------
    WindModelError
        If a setting is out of range or ``duration`` or ``dt`` is not positive.
    """
    st, n_out, n_rec, k, df, ks = _synthesis(v_mean, duration, dt, layout, decay_scale,
                                             lf_level, hub_height)
    xy = layout_xy(st["layout"], n_turbines, spacing_m, radius_m)
    lines = k * df
    amp, delay = _line_factors(lines, df, xy, v_mean, sigma, st["lf_level"], radius_m,
                               hub_height, ks)
    root = _coherence_sqrt(lines, xy, v_mean, sigma, st["decay_scale"])
    rng = np.random.default_rng(int(seed))
    xi = np.exp(2j * np.pi * rng.uniform(size=(k.size, xy.shape[0])))
    z = np.einsum("kij,kj->ki", root, xi) * amp[:, None]
    z *= delay
    spec = np.zeros((n_rec // 2 + 1, xy.shape[0]), dtype=complex)
    spec[k] = 0.5 * n_rec * z
    t, v = _windowed(spec, n_rec, n_out, dt, v_mean)
    src = (f"wtcontrol.models.wind.farm_scale.farm_field(v_mean={v_mean:g}, sigma={sigma:.6g}, duration="
           f"{duration:g}, dt={dt:g}, seed={int(seed)}, layout={st['layout']!r}, n_turbines="
           f"{n_turbines}, decay_scale={st['decay_scale']:g}, lf_level={st['lf_level']:g}): "
           "farm-scale coherence (Sorensen 2008), Kaimal + low-frequency spectrum")
    return CoherentWind(t, v, src)


@_documented
def farm_average_direct(v_mean: float, sigma: float, duration: float, dt: float, seed: int, *,
                        layout: str = "compact", n_turbines: int = 20,
                        spacing_m: float | None = None, radius_m: float | None = None,
                        decay_scale: float = 1.0, lf_level: float = LF_LEVEL,
                        hub_height: float = 80.0) -> tuple[np.ndarray, np.ndarray]:
    """The farm-average wind directly, one series per seed.

    Random-phase synthesis of :func:`farm_average_psd` over the same record and window as
    :func:`farm_field` (whose farm mean it equals in distribution, not sample by sample).

    Parameters
    ----------
    {parameters}

    Returns
    -------
    t : numpy.ndarray
        Times [s].
    v : numpy.ndarray
        Farm-average wind [m/s].

    Raises
    ------
    WindModelError
        If a setting is out of range or ``duration`` or ``dt`` is not positive.
    """
    st, n_out, n_rec, k, df, ks = _synthesis(v_mean, duration, dt, layout, decay_scale,
                                             lf_level, hub_height)
    lines = k * df
    s = farm_average_psd(lines, v_mean, sigma, layout=st["layout"], n_turbines=n_turbines,
                         spacing_m=spacing_m, radius_m=radius_m,
                         decay_scale=st["decay_scale"], lf_level=st["lf_level"],
                         hub_height=hub_height, kaimal_scale=ks)
    rng = np.random.default_rng(int(seed))
    spec = np.zeros(n_rec // 2 + 1, dtype=complex)
    spec[k] = 0.5 * n_rec * np.sqrt(2.0 * s * df) * np.exp(2j * np.pi * rng.uniform(size=k.size))
    return _windowed(spec, n_rec, n_out, dt, v_mean)


# ------------------------------------------------------------------------------------------
# Validation helpers
# ------------------------------------------------------------------------------------------
def spectral_slope(f: np.ndarray, s: np.ndarray, band: Sequence[float]) -> float:
    """Least-squares slope of log S against log f over ``band`` = (f_lo, f_hi) [Hz].

    Parameters
    ----------
    f : array_like
        Frequencies [Hz].
    s : array_like
        Spectrum at ``f`` [any unit]; lines with S <= 0 are left out.
    band : sequence of float
        (f_lo, f_hi) [Hz].

    Returns
    -------
    float
        The slope [-] (Kaimal's inertial range: -5/3).

    Raises
    ------
    WindModelError
        If fewer than 3 lines fall in the band.
    """
    f = np.asarray(f, dtype=float)
    s = np.asarray(s, dtype=float)
    m = (f >= band[0]) & (f <= band[1]) & (s > 0)
    if m.sum() < 3:
        raise WindModelError(f"spectral_slope: fewer than 3 lines in {tuple(band)} Hz")
    return float(np.polyfit(np.log(f[m]), np.log(s[m]), 1)[0])


DEFAULT_MODEL = "farm-scale"
"""The farm's wind model when none is given (:func:`wtcontrol.models.wind.synthesise`,
:func:`wtcontrol.models.wind.turbine_winds`, scenarios, sweeps) -- except with ``method="filter"``,
the IEC model's cheap path, which implies ``"iec"`` (:func:`default_model`)."""


def default_model(method: str | None = None) -> str:
    """The wind model a series gets when none is given.

    Parameters
    ----------
    method : str or None, optional
        The synthesis method (:func:`wtcontrol.models.wind.synthesise`).

    Returns
    -------
    str
        ``"iec"`` for ``method="filter"`` (the filters are fitted to the IEC field), else
        :data:`DEFAULT_MODEL`.
    """
    return "iec" if method == "filter" else DEFAULT_MODEL


def describe(model: str | None = None, v_mean: float = 8.5, sigma: float | None = None) -> str:
    """One line for reports: the farm's wind model with its layout.

    For the farm-scale model also its decay factors and low-frequency level at ``v_mean``.

    Parameters
    ----------
    model : str or None, optional
        The wind model; None: :data:`DEFAULT_MODEL`.
    v_mean : float, optional
        Mean wind speed [m/s].
    sigma : float or None, optional
        Standard deviation of the wind [m/s]; None: the normal turbulence's at ``v_mean``.

    Returns
    -------
    str
        The description.

    Raises
    ------
    WindModelError
        If ``model`` is unknown.
    """
    model = check_model(DEFAULT_MODEL if model is None else model)
    if model == "iec":
        return ("wind model 'iec': pyconturb, Kaimal spectra with IEC 61400-1 coherence, 20 "
                "turbines in one row across the wind 5 D apart, rotor-effective wind = mean of "
                "12 disc points, farm = mean of the 20 rotors")
    sig = NORMAL_TURBULENCE.sigma(v_mean) if sigma is None else sigma
    a_long, a_lat = decay_factors(v_mean, sig)
    return (f"wind model 'farm-scale' (wtcontrol.models.wind.farm_scale): coherence between turbines "
            f"exp(-A f d / V) with the advection delay (Sorensen et al. 2008), A_long "
            f"{a_long:.2f} and A_lat {a_lat:.1f} at {v_mean:g} m/s (Schlez & Infield 1998); "
            f"Kaimal + low-frequency spectrum (level {LF_LEVEL:g}, A_LF "
            f"{lf_amplitude(v_mean, sig):.2f} m/s, z_i {Z_I:g} m) over a {RECORD_S:g}-s "
            f"record; compact layout: {COMPACT_PER_ROW} turbines a row across the wind, 4 rows, "
            f"{COMPACT_SPACING_D:g} D apart (Horns Rev 1's grid); rotor-effective wind through "
            "the IEC disc admittance; farm = mean of the 20 rotors")
