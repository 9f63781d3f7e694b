"""Turbulence of the wind at a point and its averages over a rotor and a farm (IEC 61400-1).

The building blocks both wind models share (:mod:`wtcontrol.models.wind` for the series and the
IEC field, :mod:`wtcontrol.models.wind.farm_scale` for the farm-scale field): the IEC turbulence
categories and models (NTM, ETM) declared as a :class:`Turbulence`, the Kaimal spectrum and its
length scale, the IEC coherence, a seeded point series, the farm's one-row layout and the
rotor discs, the rotor and farm admittances of the IEC coherence, and :class:`CoherentWind`,
the turbines' rotor-effective winds of one field.

Units: time [s], wind speed [m/s], frequency [Hz], lengths [m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "CoherentWind",
    "DISC_POINTS",
    "EXTREME_TURBULENCE",
    "FARM_SPACING_D",
    "HUB_HEIGHT",
    "NORMAL_TURBULENCE",
    "NTM_OFFSET",
    "N_TURBINES",
    "TURBULENCE_CLASSES",
    "Turbulence",
    "disc_points",
    "etm_sigma",
    "farm_admittance",
    "farm_layout",
    "field_points",
    "iec_coherence",
    "kaimal_length_scale",
    "kaimal_psd",
    "kaimal_series",
    "ntm_sigma",
    "rotor_admittance",
    "rotor_radius",
]


TURBULENCE_CLASSES: dict[str, float] = {"A+": 0.18, "A": 0.16, "B": 0.14, "C": 0.12}
"""I_ref [-] per turbulence category: the expected turbulence intensity at 15 m/s (IEC 61400-1
ed. 3, Table 1, classes A/B/C; ed. 4 adds A+)."""

NTM_OFFSET: dict[str, float] = {"expected": 3.8, "90%": 5.6}
"""b [m/s] in sigma_1 = I_ref (0.75 V_hub + b).  ``"90%"``: the 90 % quantile of sigma_1 that the
normal turbulence model (NTM) takes as its design value (IEC 61400-1 ed. 3, 6.3.1.3, eq. 11);
``"expected"``: the expected (mean) value of sigma_1 for the same category (IEC 61400-1
ed. 3, 6.3.1.3, the note on the expected value, E[sigma_1] = I_ref (0.75 V_hub + 3.8))."""


def ntm_sigma(v_hub: float, i_ref: float, percentile: str = "90%") -> float:
    """Normal turbulence: sigma_1 = I_ref (0.75 V_hub + b) [m/s] (IEC 61400-1 ed. 3, 6.3.1.3).

    ``percentile`` "90%" (b = 5.6 m/s, the NTM design value) or "expected" (b = 3.8 m/s, the
    mean value of sigma_1 for that category); see :data:`NTM_OFFSET`.

    Parameters
    ----------
    v_hub : float
        Mean wind speed at the hub [m/s].
    i_ref : float
        Reference turbulence intensity I_ref [-] (:data:`TURBULENCE_CLASSES`).
    percentile : {"90%", "expected"}, optional
        Which value of sigma_1: the 90 % quantile (default) or the expected value.

    Returns
    -------
    float
        Standard deviation sigma_1 of the longitudinal wind [m/s].

    Raises
    ------
    ValueError
        If ``percentile`` is not a key of :data:`NTM_OFFSET`.
    """
    if percentile not in NTM_OFFSET:
        raise ValueError(f"percentile must be one of {sorted(NTM_OFFSET)}, got {percentile!r}")
    return i_ref * (0.75 * v_hub + NTM_OFFSET[percentile])


def etm_sigma(v_hub: float, i_ref: float, v_ave: float, c: float = 2.0) -> float:
    """Extreme turbulence model [m/s] (IEC 61400-1 ed. 3, 6.3.2.3).

    sigma_1 = c I_ref (0.072 (V_ave/c + 3)(V_hub/c - 4) + 10), c = 2 m/s; V_ave is the annual
    mean at hub height (0.2 V_ref: 10 m/s for class I).

    Parameters
    ----------
    v_hub : float
        Mean wind speed at the hub [m/s].
    i_ref : float
        Reference turbulence intensity I_ref [-].
    v_ave : float
        Annual mean wind speed at hub height V_ave [m/s].
    c : float, optional
        The ETM constant c [m/s] (IEC: 2 m/s).

    Returns
    -------
    float
        Standard deviation sigma_1 of the longitudinal wind [m/s].
    """
    return c * i_ref * (0.072 * (v_ave / c + 3.0) * (v_hub / c - 4.0) + 10.0)


@dataclass(frozen=True)
class Turbulence:
    """The turbulence of a series, declared: an IEC model with category and percentile, or a TI.

    ``model``: ``"NTM"`` (sigma from :func:`ntm_sigma` with ``percentile``), ``"ETM"``
    (:func:`etm_sigma` with ``v_ave``, ``c``) or ``"TI"`` (sigma = ``ti`` V_hub).  ``turb_class``
    names the category of :data:`TURBULENCE_CLASSES`; ``i_ref`` overrides its I_ref.

    Parameters
    ----------
    model : {"NTM", "ETM", "TI"}, optional
        The turbulence model.
    turb_class : str, optional
        Turbulence category, a key of :data:`TURBULENCE_CLASSES` (NTM, ETM).
    percentile : {"expected", "90%"}, optional
        Which sigma_1 of the NTM (:data:`NTM_OFFSET`).
    i_ref : float or None, optional
        Reference intensity I_ref [-] in (0, 0.5], overriding the category's.
    ti : float or None, optional
        Turbulence intensity [-] in (0, 0.5] of the model "TI" (only there).
    v_ave : float, optional
        Annual mean wind speed V_ave of the ETM [m/s].
    c : float, optional
        The ETM constant c [m/s].

    Raises
    ------
    ValueError
        If the model is unknown, a field is out of its range, or ``ti`` is given to a model
        other than "TI".
    """

    model: str = "NTM"
    turb_class: str = "B"
    percentile: str = "expected"
    i_ref: float | None = None
    ti: float | None = None
    v_ave: float = 10.0
    c: float = 2.0

    def __post_init__(self) -> None:
        if self.model not in ("NTM", "ETM", "TI"):
            raise ValueError(f"turbulence model must be 'NTM', 'ETM' or 'TI', got {self.model!r}")
        if self.model == "TI":
            if self.ti is None or not 0.0 < self.ti <= 0.5:
                raise ValueError(f"turbulence model 'TI' needs 0 < ti <= 0.5, got {self.ti!r}")
            return
        if self.ti is not None:
            raise ValueError("ti belongs to the turbulence model 'TI'")
        if self.i_ref is None and self.turb_class not in TURBULENCE_CLASSES:
            raise ValueError(f"turbulence class must be one of {sorted(TURBULENCE_CLASSES)}, "
                             f"got {self.turb_class!r}")
        if self.i_ref is not None and not 0.0 < self.i_ref <= 0.5:
            raise ValueError(f"i_ref must be in (0, 0.5], got {self.i_ref!r}")
        if self.percentile not in NTM_OFFSET:
            raise ValueError(f"percentile must be one of {sorted(NTM_OFFSET)}, "
                             f"got {self.percentile!r}")
        if self.v_ave <= 0 or self.c <= 0:
            raise ValueError("v_ave and c must be positive [m/s]")

    @property
    def reference_intensity(self) -> float:
        """I_ref [-] (the class's, or ``i_ref``); NaN for model 'TI'."""
        if self.model == "TI":
            return math.nan
        return TURBULENCE_CLASSES[self.turb_class] if self.i_ref is None else float(self.i_ref)

    def sigma(self, v_hub: float) -> float:
        """Standard deviation of the longitudinal wind at the hub [m/s] at mean ``v_hub``.

        Parameters
        ----------
        v_hub : float
            Mean wind speed at the hub [m/s].

        Returns
        -------
        float
            The standard deviation sigma_1 [m/s]: ``ti`` V_hub, :func:`ntm_sigma` or :func:`etm_sigma`.
        """
        if self.model == "TI":
            return float(self.ti) * v_hub  # type: ignore[arg-type]
        if self.model == "NTM":
            return ntm_sigma(v_hub, self.reference_intensity, self.percentile)
        return etm_sigma(v_hub, self.reference_intensity, self.v_ave, self.c)

    def describe(self, v_hub: float) -> str:
        """One line: the model, its basis and sigma and TI at ``v_hub``.

        Parameters
        ----------
        v_hub : float
            Mean wind speed at the hub [m/s].

        Returns
        -------
        str
            The model, its category or I_ref, sigma [m/s] and TI [%].
        """
        s = self.sigma(v_hub)
        at = f"sigma {s:.3f} m/s, TI {100 * s / v_hub:.1f} % at {v_hub:g} m/s"
        if self.model == "TI":
            return f"turbulence intensity given directly: {at}"
        cls = (f"class {self.turb_class} (I_ref {self.reference_intensity:g})" if self.i_ref is None
               else f"I_ref {self.i_ref:g}")
        if self.model == "NTM":
            b = NTM_OFFSET[self.percentile]
            what = "expected value" if self.percentile == "expected" else "90 % quantile"
            return (f"IEC 61400-1 NTM, {cls}, {what} sigma = I_ref (0.75 V + {b:g}): {at}")
        return (f"IEC 61400-1 ETM, {cls}, V_ave {self.v_ave:g} m/s, c {self.c:g} m/s: {at}")


NORMAL_TURBULENCE = Turbulence("NTM", "B", "expected")
"""The normal series' turbulence: IEC 61400-1 ed. 3, NTM, category B (medium, I_ref 0.14),
*expected* value of sigma_1 = I_ref (0.75 V_hub + 3.8) (6.3.1.3): sigma 1.42 m/s, TI 16.8 % at
8.5 m/s.  Source: the expected (mean) sigma of the middle IEC category -- a typical value, not
the 90 % design quantile that the NTM uses for loads (which gave TI 22 % before).
The cited range of normal-wind TI at 8.5 m/s is class C expected (14.4 %) to class A 90 %
(22.5 %)."""

EXTREME_TURBULENCE = Turbulence("ETM", "A", v_ave=10.0, c=2.0)
"""The extreme series' turbulence (its stated basis, unchanged): IEC 61400-1 ed. 3 ETM, class A
(I_ref 0.16), V_ave 10 m/s (class I), c = 2 m/s (6.3.2.3)."""


def kaimal_length_scale(hub_height: float) -> float:
    """Longitudinal Kaimal integral scale L_u = 8.1 Lambda_1 [m].

    Lambda_1 = 0.7 z for z <= 60 m, 42 m above (IEC 61400-1 ed. 3, 6.3.1.3, Annex B); the
    coherence scale L_c of :func:`iec_coherence` has the same value (Annex B, eq. B.4).

    Parameters
    ----------
    hub_height : float
        Hub height z [m].

    Returns
    -------
    float
        L_u [m].
    """
    lam1 = 0.7 * hub_height if hub_height <= 60.0 else 42.0
    return 8.1 * lam1


def kaimal_psd(f: np.ndarray, sigma: float, v_hub: float, length_scale: float) -> np.ndarray:
    """One-sided Kaimal spectrum S(f) = sigma^2 (4L/V) / (1 + 6 f L/V)^(5/3) [m^2/s^2/Hz].

    IEC 61400-1 ed. 3, Annex B, eq. B.2.

    Parameters
    ----------
    f : array_like
        Frequencies [Hz].
    sigma : float
        Standard deviation of the wind [m/s].
    v_hub : float
        Mean wind speed at the hub [m/s].
    length_scale : float
        Integral scale L [m] (:func:`kaimal_length_scale`).

    Returns
    -------
    numpy.ndarray
        S(f) [m^2/s^2/Hz], the shape of ``f``.
    """
    f = np.asarray(f, dtype=float)
    lv = length_scale / v_hub
    return sigma**2 * 4.0 * lv / (1.0 + 6.0 * f * lv) ** (5.0 / 3.0)


def iec_coherence(f: np.ndarray, d: np.ndarray, v_hub: float, l_c: float) -> np.ndarray:
    """IEC coherence of the longitudinal wind at two points a distance d [m] apart.

    The points lie in the plane across the wind:
    exp(-12 sqrt((f d / V)^2 + (0.12 d / L_c)^2)) [-] (IEC 61400-1 ed. 3, Annex B, eq. B.4;
    the model pyconturb's ``coh_model="iec"`` implements).  ``f`` and ``d`` broadcast.

    Parameters
    ----------
    f : array_like
        Frequencies [Hz].
    d : array_like
        Distances between the two points [m].
    v_hub : float
        Mean wind speed at the hub [m/s].
    l_c : float
        Coherence scale L_c [m] (:func:`kaimal_length_scale`).

    Returns
    -------
    numpy.ndarray
        Coherence [-], the broadcast shape of ``f`` and ``d``.
    """
    f = np.asarray(f, dtype=float)
    d = np.asarray(d, dtype=float)
    return np.exp(-12.0 * np.sqrt((f * d / v_hub) ** 2 + (0.12 * d / l_c) ** 2))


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
    different duration or dt gives a different series.  Returns (t from 0, u).  Used by the
    cheap path (``synthesise(..., method="filter")``); the coherent field is pyconturb's.

    Parameters
    ----------
    v_mean : float
        Mean wind speed [m/s] (sets the spectrum's shape).
    sigma : float
        Standard deviation of the series [m/s], >= 0.
    duration : float
        Length of the series [s], > 0.
    dt : float
        Sample step [s], > 0.
    seed : int
        Seed of ``numpy.random.default_rng``.
    hub_height : float, optional
        Hub height [m] (sets the length scale, :func:`kaimal_length_scale`).

    Returns
    -------
    t : numpy.ndarray
        Times [s], from 0 in steps of ``dt``.
    u : numpy.ndarray
        Turbulence [m/s], zero mean.

    Raises
    ------
    ValueError
        If ``duration`` or ``dt`` is not positive, ``sigma`` is negative or the series would
        have fewer than 4 samples.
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
# The farm: layout, rotor discs, the spatially coherent field (pyconturb)
# --------------------------------------------------------------------------------------------


def rotor_radius() -> float:
    """Rotor radius of one turbine [m].

    :attr:`wtcontrol.core.params.TurbineParams.radius` (46.63 m, from rated power at rated
    wind with c_p,n, eq. 2.4) -- the one source of that constant.

    Returns
    -------
    float
        Rotor radius R [m].
    """
    from ...core.params import TurbineParams

    return TurbineParams().radius


N_TURBINES = 20
"""Turbines of the farm [-] (thesis Sec. 6.2: 20 x 3 MW)."""
FARM_SPACING_D = 5.0
"""Spacing of neighbouring turbines [rotor diameters]: chosen (usual cross-wind spacing in a row
is 3-5 D; the larger end keeps wakes out of a model without wakes)."""
DISC_POINTS = 12
"""Points per rotor disc [-] averaged for the rotor-effective wind: chosen (equal-area
sunflower layout; with 12 points the rotor average is resolved up to f R / V ~ 1, and the
variance the discretisation leaves above it is under 2 % of the rotor's)."""
HUB_HEIGHT = 80.0
"""Hub height [m]: chosen (a 3-MW class turbine; above 60 m the IEC length scales are fixed)."""


def farm_layout(
    n_turbines: int = N_TURBINES, spacing_m: float | None = None, hub_height: float = HUB_HEIGHT
) -> np.ndarray:
    """Hub positions (y, z) [m] of the farm: one straight row across the wind.

    Stated layout (chosen): ``n_turbines`` hubs at height ``hub_height`` on a line
    perpendicular to the mean wind, ``spacing_m`` apart (default :data:`FARM_SPACING_D`
    rotor diameters, 466 m; the row is 8.9 km long).  A row across the wind is the layout in
    which IEC's cross-wind coherence applies as it stands: turbines one behind the other
    would need an along-wind coherence model (and wakes) that the standard does not give.

    Parameters
    ----------
    n_turbines : int, optional
        Number of turbines [-], >= 1.
    spacing_m : float or None, optional
        Hub spacing [m]; None: :data:`FARM_SPACING_D` rotor diameters.
    hub_height : float, optional
        Hub height [m].

    Returns
    -------
    numpy.ndarray
        Hub positions, shape (n_turbines, 2): y [m] from 0, z [m].

    Raises
    ------
    ValueError
        If ``n_turbines`` < 1 or the spacing is not positive.
    """
    if n_turbines < 1:
        raise ValueError(f"n_turbines must be >= 1, got {n_turbines}")
    s = FARM_SPACING_D * 2.0 * rotor_radius() if spacing_m is None else float(spacing_m)
    if s <= 0:
        raise ValueError(f"spacing_m must be positive, got {spacing_m}")
    y = s * np.arange(n_turbines, dtype=float)
    return np.column_stack([y, np.full(n_turbines, float(hub_height))])


def disc_points(radius_m: float | None = None, n: int = DISC_POINTS) -> np.ndarray:
    """Offsets (dy, dz) [m] of ``n`` points covering a rotor disc with equal areas.

    Sunflower layout: r_k = R sqrt((k - 1/2)/n), theta_k = k x golden angle, k = 1..n, so the
    plain mean over the points approximates the disc average.

    Parameters
    ----------
    radius_m : float or None, optional
        Disc radius R [m]; None: :func:`rotor_radius`.
    n : int, optional
        Number of points [-], >= 1.

    Returns
    -------
    numpy.ndarray
        Offsets from the hub, shape (n, 2) [m].

    Raises
    ------
    ValueError
        If ``n`` < 1 or the radius is not positive.
    """
    r_m = rotor_radius() if radius_m is None else float(radius_m)
    if n < 1 or r_m <= 0:
        raise ValueError(f"need n >= 1 points and a positive radius, got {n}, {radius_m}")
    k = np.arange(1, n + 1, dtype=float)
    r = r_m * np.sqrt((k - 0.5) / n)
    th = k * math.pi * (3.0 - math.sqrt(5.0))
    return np.column_stack([r * np.cos(th), r * np.sin(th)])


def field_points(
    n_turbines: int = N_TURBINES,
    spacing_m: float | None = None,
    radius_m: float | None = None,
    n_disc: int = DISC_POINTS,
    hub_height: float = HUB_HEIGHT,
) -> np.ndarray:
    """All points (y, z) [m] of the field, turbine by turbine (n_turbines * n_disc rows).

    Parameters
    ----------
    n_turbines : int, optional
        Number of turbines [-] (:func:`farm_layout`).
    spacing_m : float or None, optional
        Hub spacing [m] (:func:`farm_layout`).
    radius_m : float or None, optional
        Rotor radius [m] (:func:`disc_points`).
    n_disc : int, optional
        Points per rotor disc [-] (:func:`disc_points`).
    hub_height : float, optional
        Hub height [m].

    Returns
    -------
    numpy.ndarray
        Points, shape (n_turbines * n_disc, 2) [m]: turbine 0's disc points first.
    """
    hubs = farm_layout(n_turbines, spacing_m, hub_height)
    disc = disc_points(radius_m, n_disc)
    return (hubs[:, None, :] + disc[None, :, :]).reshape(-1, 2)


def _mean_coherence(f: np.ndarray, pts: np.ndarray, v_mean: float, hub_height: float,
                    groups: int = 1) -> np.ndarray:
    """Mean over point pairs of the IEC coherence: within each of ``groups`` equal groups of
    consecutive points (groups = n_turbines: per rotor) or over all (groups = 1)."""
    f = np.atleast_1d(np.asarray(f, dtype=float))
    l_c = kaimal_length_scale(hub_height)
    m = pts.shape[0] // groups
    out = np.zeros(f.size)
    for g in range(groups):
        p = pts[g * m:(g + 1) * m]
        d = np.hypot(*(p[:, None, :] - p[None, :, :]).transpose(2, 0, 1)).ravel()
        out += iec_coherence(f[:, None], d[None, :], v_mean, l_c).mean(axis=1)
    return out / groups


def rotor_admittance(
    f: np.ndarray,
    v_mean: float,
    radius_m: float | None = None,
    n_disc: int = DISC_POINTS,
    hub_height: float = HUB_HEIGHT,
) -> np.ndarray:
    """|F_r(f)| [-]: amplitude ratio of the rotor-effective wind to the point wind.

    The rotor-effective wind is the mean over the disc points; for IEC coherence
    |F_r|^2 = (1/n^2) sum_pq coh(f, d_pq).

    Tends to 1/sqrt(n) at high frequency (the points decorrelate) and stays below 1 at f = 0
    (the 0.12 d / L_c term of the IEC coherence).

    Parameters
    ----------
    f : array_like
        Frequencies [Hz].
    v_mean : float
        Mean wind speed [m/s].
    radius_m : float or None, optional
        Rotor radius [m]; None: :func:`rotor_radius`.
    n_disc : int, optional
        Points per rotor disc [-].
    hub_height : float, optional
        Hub height [m] (sets L_c).

    Returns
    -------
    numpy.ndarray
        |F_r(f)| [-], one value per frequency.
    """
    pts = disc_points(radius_m, n_disc)
    return np.sqrt(_mean_coherence(f, pts, v_mean, hub_height))


def farm_admittance(
    f: np.ndarray,
    v_mean: float,
    n_turbines: int = N_TURBINES,
    spacing_m: float | None = None,
    radius_m: float | None = None,
    n_disc: int = DISC_POINTS,
    hub_height: float = HUB_HEIGHT,
) -> np.ndarray:
    """|F_farm(f)| [-]: amplitude ratio of the farm-average wind to the point wind.

    The farm-average wind is the mean of the rotor-effective winds, i.e. of all field points,
    for IEC coherence.

    Parameters
    ----------
    f : array_like
        Frequencies [Hz].
    v_mean : float
        Mean wind speed [m/s].
    n_turbines : int, optional
        Number of turbines [-].
    spacing_m : float or None, optional
        Hub spacing [m] (:func:`farm_layout`).
    radius_m : float or None, optional
        Rotor radius [m] (:func:`disc_points`).
    n_disc : int, optional
        Points per rotor disc [-].
    hub_height : float, optional
        Hub height [m].

    Returns
    -------
    numpy.ndarray
        |F_farm(f)| [-], one value per frequency.
    """
    pts = field_points(n_turbines, spacing_m, radius_m, n_disc, hub_height)
    return np.sqrt(_mean_coherence(f, pts, v_mean, hub_height))


@dataclass(frozen=True)
class CoherentWind:
    """Rotor-effective winds of every turbine of the farm from one coherent field.

    ``rotor[:, i]`` [m/s] is turbine i's rotor-effective wind (mean over its disc points);
    :attr:`farm` is their mean; ``t`` [s]; ``source`` says how it was made.

    Parameters
    ----------
    t : numpy.ndarray
        Times [s].
    rotor : numpy.ndarray
        Rotor-effective winds [m/s], shape (len(t), n_turbines).
    source : str
        How the field was made.
    """

    t: np.ndarray
    rotor: np.ndarray
    source: str

    @property
    def farm(self) -> np.ndarray:
        """Farm-average wind [m/s]: the mean of the turbines' rotor-effective winds."""
        return self.rotor.mean(axis=1)

    @property
    def n_turbines(self) -> int:
        """Number of turbines [-]: the columns of ``rotor``."""
        return int(self.rotor.shape[1])
