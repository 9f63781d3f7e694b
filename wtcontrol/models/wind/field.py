"""The IEC model's coherent field: pyconturb's Kaimal spectra with the IEC coherence over the
farm's rotor discs, averaged per rotor, cached per seed.

:func:`point_field` is the unconstrained field at given points; :func:`coherent_field` puts
it on the stated layout (:func:`~wtcontrol.models.wind.turbulence.field_points`), averages
each rotor's disc and keeps the unit-sigma fluctuation in the user cache
(``wtcontrol.runtime.cache.shared_dir("wind")``), keyed by the arguments, the text of this
module and of :mod:`wtcontrol.models.wind.turbulence` (every function that makes the field
lives in them) and the versions of the libraries that compute it.

Units: time [s], wind speed [m/s], frequency [Hz], lengths [m].
"""

from __future__ import annotations

import functools
import hashlib
import os
import tempfile
import warnings
from pathlib import Path

import numpy as np

from . import turbulence
from .turbulence import (
    DISC_POINTS,
    FARM_SPACING_D,
    HUB_HEIGHT,
    N_TURBINES,
    CoherentWind,
    field_points,
    kaimal_length_scale,
    kaimal_psd,
    rotor_radius,
)

__all__ = ["coherent_field", "point_field"]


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
    """Longitudinal wind at ``points``: pyconturb's unconstrained field.

    ``pyconturb.gen_turb`` with the IEC coherence (``coh_model="iec"``, L_c from
    :func:`~wtcontrol.models.wind.turbulence.kaimal_length_scale`), the Kaimal spectrum
    :func:`~wtcontrol.models.wind.turbulence.kaimal_psd` at every point with the hub-height
    length scale, standard deviation ``sigma`` at every point and a uniform mean ``v_mean`` (no
    shear: the mean is the hub's).  Like any such synthesis the record is periodic and each
    point's sample std is ``sigma`` (the spectrum is scaled to the resolved band 1/(n dt) ..
    1/(2 dt)).

    The coherence is factored once (:func:`_coherence_file`) and ``gen_turb`` reads it one
    frequency at a time (``nf_chunk=1``): with a larger ``nf_chunk``, pyconturb 2.7's
    ``gen_turb`` takes every nf_chunk-th frequency's coherence from the previous chunk's first
    line (f = 0 for the first chunk).  pyconturb seeds numpy's global generator; its state is
    restored afterwards.

    Parameters
    ----------
    points : array_like
        Points (y, z) [m], shape (n_points >= 2, 2).
    v_mean : float
        Mean wind speed at every point [m/s].
    sigma : float
        Standard deviation at every point [m/s].
    duration : float
        Length [s].
    dt : float
        Sample step [s].
    seed : int
        Seed of the synthesis.
    hub_height : float, optional
        Hub height [m] (sets the length scales).

    Returns
    -------
    t : numpy.ndarray
        Times [s], shape (n,).
    v : numpy.ndarray
        Wind speeds [m/s], shape (n, n_points).

    Raises
    ------
    ImportError
        If pyconturb is not installed.
    ValueError
        If ``points`` is not an (n >= 2, 2) array.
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
    :mod:`wtcontrol.models.wind.turbulence` (every function that makes the field lives in them)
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
    src = hashlib.sha256(Path(__file__).read_bytes()
                         + Path(turbulence.__file__).read_bytes()).hexdigest()
    return f"; wind/field.py + wind/turbulence.py {src}; " + ", ".join(vers)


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
    """The farm's coherent wind for one seed: :func:`point_field`, averaged per rotor.

    The field is made over :func:`field_points` (the stated layout, ``n_disc`` points per
    disc).

    Computed once per seed and geometry at unit sigma, rescaled to ``sigma``, and kept in the
    user cache (``wtcontrol.runtime.cache.shared_dir("wind")``, one ``.npy`` per seed and settings
    keyed by the arguments, this module's text and the library versions, written atomically;
    never in the package; kept across source edits elsewhere).  A 600-s, 20-turbine field
    takes ~2 s to factor the coherence (once per process and geometry) and ~0.5 s per seed
    (2-core machine, unloaded).

    Parameters
    ----------
    v_mean : float
        Mean wind speed [m/s].
    sigma : float
        Standard deviation of the point wind [m/s].
    duration : float
        Length [s].
    dt : float
        Sample step [s].
    seed : int
        Seed of the synthesis.
    n_turbines : int, optional
        Number of turbines [-] in the row.
    spacing_m : float or None, optional
        Hub spacing [m]; None: :data:`FARM_SPACING_D` rotor diameters.
    radius_m : float or None, optional
        Rotor radius [m]; None: :func:`rotor_radius`.
    n_disc : int, optional
        Points per rotor disc [-].
    hub_height : float, optional
        Hub height [m].
    cache : bool, optional
        Read and write the unit-sigma field in the user cache.

    Returns
    -------
    CoherentWind
        The turbines' rotor-effective winds [m/s].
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
        from ...runtime.cache import shared_dir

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
                from ...runtime.files import atomic_path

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
