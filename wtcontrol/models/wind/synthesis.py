"""Synthesis of the normal (NTM) and extreme (ETM) series of the thesis's Ch. 6, and every
turbine's wind of one field.

:func:`synthesise` makes a seeded series by one of three methods -- the farm's coherent field
(farm-scale model, :mod:`wtcontrol.models.wind.farm_scale`, or the IEC field,
:mod:`wtcontrol.models.wind.field`), the IEC model's fitted filters
(:mod:`wtcontrol.models.wind.filters`), or the farm-scale model's farm average made directly;
:func:`turbine_winds` gives every turbine's rotor-effective wind of the same field.

Units: time [s], wind speed [m/s].
"""

from __future__ import annotations

import math

import numpy as np

from . import farm_scale
from .field import coherent_field
from .filters import _apply_tf, farm_filter_tf, rotor_filter_tf
from .series import WindBandError, WindSeries
from .turbulence import (
    EXTREME_TURBULENCE,
    HUB_HEIGHT,
    N_TURBINES,
    NORMAL_TURBULENCE,
    CoherentWind,
    Turbulence,
    kaimal_series,
    rotor_radius,
)

__all__ = ["METHODS", "synthesise", "turbine_winds"]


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
:func:`wtcontrol.models.wind.farm_scale.farm_average_direct`)."""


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
        The farm's wind model (default :data:`wtcontrol.models.wind.farm_scale.DEFAULT_MODEL`;
        with ``method="filter"``, whose cheap path it is, ``"iec"``):
        ``"farm-scale"`` (:mod:`wtcontrol.models.wind.farm_scale`: coherence between turbines after
        Sorensen et al. 2008, Kaimal + low-frequency spectrum; methods "coherent" and
        "direct") or ``"iec"`` (the pyconturb field, layout "row" only; methods "coherent"
        and "filter").
    layout : {"compact", "row"}, optional
        The farm's layout (farm-scale model; default "compact"; IEC: "row").
    decay_scale : float, optional
        Both coherence decay factors times this (> 0; farm-scale model, default 1).
    lf_level : float, optional
        Level of the low-frequency spectrum (>= 0; farm-scale model, default
        :data:`wtcontrol.models.wind.farm_scale.LF_LEVEL`).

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
    wtcontrol.models.wind.farm_scale.WindModelError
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
    if kind not in _KIND_DEFAULTS:
        raise ValueError(f"unknown wind kind {kind!r}; expected one of {sorted(_KIND_DEFAULTS)}")
    if method not in METHODS:
        raise ValueError(f"unknown wind method {method!r}; expected one of {METHODS}")
    wm = farm_scale.resolve(farm_scale.default_model(method) if model is None else model, layout,
                           decay_scale, lf_level, where=f"{kind} wind, seed {seed}")
    allowed = ("coherent", "filter") if wm["model"] == "iec" else ("coherent", "direct")
    if method not in allowed:
        raise farm_scale.WindModelError(
            f"{kind} wind, seed {seed}: method {method!r} with model = {wm['model']!r}; "
            f"that model makes {list(allowed)}")
    if method == "direct" and not farm:
        raise farm_scale.WindModelError(f"{kind} wind, seed {seed}: method 'direct' makes the "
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
            _, v = farm_scale.farm_average_direct(vm, sigma, duration, dt, seed, **fkw)
            how = (f"farm-scale model, farm average synthesised directly, layout "
                   f"{wm['layout']!r}, decay_scale {wm['decay_scale']:g}, lf_level "
                   f"{wm['lf_level']:g}")
        else:
            fld = farm_scale.farm_field(vm, sigma, duration, dt, seed, **fkw)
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
    """Every turbine's rotor-effective wind of the field ``synthesise(kind, seed, ...)`` averages.

    Same turbulence, mean, layout and cache as ``synthesise(kind, seed, duration, dt)``:
    ``rotor[:, k]`` drives turbine k + 1 of an individual farm
    (``build_island(farm="individual")``), and its :attr:`CoherentWind.farm` mean is the
    aggregated farm's series.  No band check: a single rotor may leave the farm's band.

    Parameters
    ----------
    kind : {"normal", "extreme"}
        The wind kind (mean and turbulence defaults, Sec. 6.4).
    seed : int
        The random seed.
    duration : float, optional
        Length [s].
    dt : float, optional
        Sample step [s].
    n_turbines : int, optional
        Number of turbines [-].
    v_mean : float or None, optional
        Mean wind speed [m/s]; None: the kind's.
    turbulence : Turbulence or None, optional
        The declared turbulence; None: the kind's.
    model : {"farm-scale", "iec"} or None, optional
        The wind model; None: :data:`wtcontrol.models.wind.farm_scale.DEFAULT_MODEL`.
    layout : str or None, optional
        Farm layout, as :func:`synthesise`.
    decay_scale : float or None, optional
        Scale on the coherence decay factors [-] (farm-scale model), as :func:`synthesise`.
    lf_level : float or None, optional
        Low-frequency level [-] (farm-scale model), as :func:`synthesise`.
    spacing_m : float or None, optional
        Hub spacing [m]; None: the layout's default.

    Returns
    -------
    CoherentWind
        The turbines' rotor-effective winds [m/s].

    Raises
    ------
    ValueError
        If ``kind`` is unknown.
    wtcontrol.models.wind.farm_scale.WindModelError
        If a wind-model setting is unknown or out of range.
    """
    if kind not in _KIND_DEFAULTS:
        raise ValueError(f"unknown wind kind {kind!r}; expected one of {sorted(_KIND_DEFAULTS)}")
    d = _KIND_DEFAULTS[kind]
    vm = float(d["v_mean"] if v_mean is None else v_mean)  # type: ignore[arg-type]
    turb = _resolve_turbulence(kind, turbulence, None, None, None, None, None, None)
    wm = farm_scale.resolve(farm_scale.DEFAULT_MODEL if model is None else model, layout,
                           decay_scale, lf_level, where=f"{kind} wind, seed {seed}")
    if wm["model"] == "farm-scale":
        return farm_scale.farm_field(vm, turb.sigma(vm), duration, dt, seed,
                                    layout=wm["layout"], n_turbines=n_turbines,
                                    spacing_m=spacing_m, decay_scale=wm["decay_scale"],
                                    lf_level=wm["lf_level"])
    return coherent_field(vm, turb.sigma(vm), duration, dt, seed, n_turbines=n_turbines,
                          spacing_m=spacing_m)
