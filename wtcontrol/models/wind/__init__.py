"""Wind speed series: load, check, synthesise (IEC 61400-1 Kaimal, coherent farm field), filter.

The thesis drives every study with measured 1-s wind series (Sec. 3.9): a "normal" and an
"extreme" series, both processed to represent (i) the wind averaged over one rotor and (ii) the
wind averaged over the whole farm.  The measurements are private, so this package substitutes
seeded synthetic series, built from stated sources:

    turbulence: IEC 61400-1 ed. 3, declared as a :class:`Turbulence` (class and percentile, or TI)
      normal:  NTM, class B, *expected* sigma_1 = I_ref (0.75 V + 3.8)  (TI 16.8 % at 8.5 m/s)
      extreme: ETM, class A, V_ave 10 m/s, c = 2 m/s                   (its stated basis)
    field (the default, ``model="farm-scale"``): :mod:`wtcontrol.models.wind.farm_scale` -- every
      turbine's rotor-effective wind with the coherence between turbines of Sorensen et al.
      (2008), Kaimal + low-frequency spectrum, on the compact layout (rows of 5 across the
      wind, 4 deep, 7 D apart) -> the farm's = mean of the 20 turbines
    field (``model="iec"``): pyconturb (DTU), Kaimal spectra with IEC coherence, at 12
      points on each of the 20 rotor discs of one row across the wind, 5 D apart, hub 80 m
      -> each turbine's rotor-effective wind = mean over its disc points
      -> the farm's = mean of the 20 turbines

The IEC field is computed once per seed (at unit turbulence, rescaled to each level) and
kept in the user cache (``wtcontrol.runtime.cache.shared_dir("wind")``, keyed by the text
of :mod:`~wtcontrol.models.wind.field` and :mod:`~wtcontrol.models.wind.turbulence`);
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

The package's modules (every public name is also imported here, so
``from wtcontrol.models import wind; wind.synthesise(...)`` is the way to use it):

``series``
    :class:`WindSeries`, :func:`check_wind`, constant and demonstration series, the errors.
``reading``
    :func:`read_wind_csv` and :func:`represent` (point, rotor or farm wind).
``turbulence``
    IEC 61400-1 turbulence (:class:`Turbulence`), Kaimal spectrum, IEC coherence, layout
    and admittances, :class:`CoherentWind`: what both wind models share.
``farm_scale``
    The farm-scale model (Sorensen et al. 2008): the farm's default wind.
``field``
    The IEC model's coherent field (pyconturb), cached per seed.
``filters``
    The IEC model's cheap path: rotor and farm filters fitted to the field's admittances.
``synthesis``
    :func:`synthesise` and :func:`turbine_winds`.
``reference``
    The shipped reference series, their seeds and their regeneration (``__main__``).

Units: time [s], wind speed [m/s], frequency [Hz], lengths [m].
"""

from __future__ import annotations

from .field import coherent_field, point_field
from .filters import (
    ROTOR_A,
    ROTOR_B,
    farm_average,
    farm_filter_params,
    farm_filter_tf,
    rotor_average,
    rotor_filter_params,
    rotor_filter_tf,
)
from .reading import REPRESENTS, read_wind_csv, represent
from .reference import (
    REFERENCE,
    REFERENCE_SEEDS,
    SEED_CANDIDATES,
    median_seed,
    reference_series,
    regenerate_reference,
)
from .series import (
    GAP_FACTOR,
    V_MAX,
    WindBandError,
    WindDataError,
    WindSeries,
    check_wind,
    constant_series,
    demo_series,
)
from .synthesis import METHODS, synthesise, turbine_winds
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
    "FARM_SPACING_D",
    "GAP_FACTOR",
    "HUB_HEIGHT",
    "METHODS",
    "NORMAL_TURBULENCE",
    "N_TURBINES",
    "REFERENCE",
    "REFERENCE_SEEDS",
    "REPRESENTS",
    "ROTOR_A",
    "ROTOR_B",
    "SEED_CANDIDATES",
    "TURBULENCE_CLASSES",
    "Turbulence",
    "V_MAX",
    "WindBandError",
    "WindDataError",
    "WindSeries",
    "check_wind",
    "coherent_field",
    "constant_series",
    "demo_series",
    "disc_points",
    "etm_sigma",
    "farm_admittance",
    "farm_average",
    "farm_filter_params",
    "farm_filter_tf",
    "farm_layout",
    "field_points",
    "iec_coherence",
    "kaimal_length_scale",
    "kaimal_psd",
    "kaimal_series",
    "median_seed",
    "ntm_sigma",
    "point_field",
    "read_wind_csv",
    "reference_series",
    "regenerate_reference",
    "represent",
    "rotor_admittance",
    "rotor_average",
    "rotor_filter_params",
    "rotor_filter_tf",
    "rotor_radius",
    "synthesise",
    "turbine_winds",
]
