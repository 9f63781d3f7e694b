"""Figures from results.  Every function takes data and returns a matplotlib Figure; saving
is the caller's (see :func:`save_figure`, which writes atomically)."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = [
    "speed_curve_figure",
    "cp_surface_figure",
    "demo_figure",
    "traces_figure",
    "save_figure",
    "save_cached",
    "cached_figure",
    "cached_drawing",
    "figure_file",
    "FIGURE_KIND",
]

#: the kind of result (:mod:`wtcontrol.runtime.results`) that keeps drawn figures' images
FIGURE_KIND = "figures"


def save_figure(fig, path: str | Path, dpi: int = 110) -> Path:
    """Save a figure atomically (a temporary file, then a rename) and close it.

    The bounding box is made tight unless the figure says it is laid out already
    (``fig.wt_tight = False``: one drawing pass instead of two).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or pathlib.Path
        The image file; its folder is made if missing.
    dpi : int
        The resolution [dots per inch].

    Returns
    -------
    pathlib.Path
        The file written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")
    tight = getattr(fig, "wt_tight", True)
    fig.savefig(tmp, dpi=dpi, bbox_inches="tight" if tight else None)
    plt.close(fig)
    os.replace(tmp, path)
    return path


def cached_figure(path: str | Path, draw, *args, dpi: int = 110, **kwargs):
    """Draw ``draw(*args, **kwargs)`` into ``path``, or copy the same image from the cache.

    A figure is a function of its data and the code that draws it: the image is kept in the
    user cache of finished results (:mod:`wtcontrol.runtime.results`, kind
    :data:`FIGURE_KIND`, under the source fingerprint's folder) keyed by the drawing
    function's name, the pickled ``args`` and ``kwargs``, ``dpi`` and the file type, and a
    later call with equal data writes the kept bytes (atomically) instead of drawing again.
    Inputs that cannot be pickled, or the cache off (``wtcontrol reproduce --fresh``), draw.

    Parameters
    ----------
    path : str or pathlib.Path
        The image file (:func:`save_figure`).
    draw : callable
        A module-level function returning a Figure, or a tuple ``(Figure, extra)`` whose
        ``extra`` (picklable) is kept with the image.
    *args
        Its arguments: everything the figure depends on besides the wtcontrol source.
    dpi : int
        The resolution [dots per inch].
    **kwargs
        Its keyword arguments (part of the key, as ``args``).

    Returns
    -------
    tuple of (pathlib.Path, Any)
        The file written, and ``extra`` (None when ``draw`` returns a bare Figure).
    """
    import pickle

    from .runtime import results
    from .runtime.files import atomic_path

    path = Path(path)
    k = None
    if results.enabled():
        try:
            k = results.key(FIGURE_KIND, draw.__module__, draw.__qualname__, path.suffix, dpi,
                            args, kwargs)
        except (pickle.PicklingError, TypeError, AttributeError):
            k = None
    if k is not None:
        got = results.load(FIGURE_KIND, k)
        if got is not results.MISSING:
            image, extra = got
            path.parent.mkdir(parents=True, exist_ok=True)
            with atomic_path(path) as tmp:
                Path(tmp).write_bytes(image)
            return path, extra
    made = draw(*args, **kwargs)
    fig, extra = made if isinstance(made, tuple) else (made, None)
    save_figure(fig, path, dpi=dpi)
    if k is not None:
        results.store(FIGURE_KIND, k, (path.read_bytes(), extra))
    return path, extra


def save_cached(path: str | Path, draw, *args, dpi: int = 110, **kwargs) -> Path:
    """:func:`cached_figure` for a ``draw`` that returns a bare Figure: the file written.

    Parameters
    ----------
    path : str or pathlib.Path
        The image file.
    draw : callable
        A module-level function returning a Figure.
    *args
        Its arguments (the figure's data).
    dpi : int
        The resolution [dots per inch].
    **kwargs
        Its keyword arguments.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    return cached_figure(path, draw, *args, dpi=dpi, **kwargs)[0]


def cached_drawing(folder: str | Path, draw, *args, executor=None, **kwargs):
    """Run ``draw(*args, folder, **kwargs)`` (figures into ``folder``), or copy its files.

    For a function that draws several figures from one set of data: its return value and
    the files it wrote directly in ``folder`` are kept in the user cache
    (:func:`wtcontrol.runtime.results.cached_folder`, kind :data:`FIGURE_KIND`) keyed by
    its name and the pickled ``args`` and ``kwargs`` (not the folder: the same figures in
    another results folder are the same files).

    Parameters
    ----------
    folder : str or pathlib.Path
        The folder the figures go into (passed to ``draw`` after ``args``).
    draw : callable
        A module-level function.
    *args
        Its data.
    executor : concurrent.futures.Executor, optional
        Passed to ``draw`` as ``pool=`` (not part of the key).
    **kwargs
        Its further data.

    Returns
    -------
    Any
        What ``draw`` returned, computed or kept.
    """
    import pickle

    from .runtime import results

    folder = Path(folder)
    extra = {} if executor is None else {"pool": executor}

    def run():
        return draw(*args, folder, **kwargs, **extra)

    if not results.enabled():
        return run()
    try:
        k = results.key(FIGURE_KIND, draw.__module__, draw.__qualname__, args, kwargs)
    except (pickle.PicklingError, TypeError, AttributeError):
        return run()
    return results.cached_folder(FIGURE_KIND, k, folder, run, recursive=False)


def _file_key(fn, data: tuple, path: Path) -> str | None:
    import pickle

    from .runtime import results

    if not results.enabled():
        return None
    try:
        return results.key(FIGURE_KIND, "file", fn.__module__, fn.__qualname__, path.suffix,
                           data)
    except (pickle.PicklingError, TypeError, AttributeError):
        return None


def _file_hit(k: str | None, path: Path):
    from .runtime import results
    from .runtime.files import atomic_path

    if k is None:
        return results.MISSING
    got = results.load(FIGURE_KIND, k)
    if got is results.MISSING:
        return got
    image, value = got
    with atomic_path(path) as tmp:
        tmp.write_bytes(image)
    return value


def _file_keep(k: str | None, path: Path, value) -> None:
    from .runtime import results

    if k is not None:
        results.store(FIGURE_KIND, k, (path.read_bytes(), value))


def _missing():
    from .runtime import results

    return results.MISSING


def figure_file(fn, *args, pool=None):
    """``fn(*data, path)`` (the last of ``args`` the file it writes), or the kept file.

    The file and ``fn``'s return value are kept in the user cache (kind
    :data:`FIGURE_KIND`) keyed by ``fn``'s name, the file type and the pickled ``data``
    (not the path: the same figure in another results folder is the same file); a later
    call with equal data writes the kept file (atomically) instead of drawing it.  Inputs
    that cannot be pickled, or the cache off, draw.  A missing figure is drawn in ``pool``
    when one is given, and kept when its task ends (the cache is read and written in this
    process only: a worker does not know of ``wtcontrol reproduce --fresh``).

    Parameters
    ----------
    fn : callable
        A module-level function ``fn(*data, path)`` writing one figure file.
    *args
        Its arguments, the file's path last.
    pool : concurrent.futures.Executor, optional
        Where a missing figure is drawn.

    Returns
    -------
    Any or concurrent.futures.Future
        ``fn``'s value; with ``pool``, a future of it (done at once for a kept file).
    """
    from concurrent.futures import Future

    *data, path = args
    path = Path(path)
    k = _file_key(fn, tuple(data), path)
    got = _file_hit(k, path)
    if got is not _missing():
        if pool is None:
            return got
        fut: Future = Future()
        fut.set_result(got)
        return fut
    if pool is None:
        value = fn(*data, path)
        _file_keep(k, path, value)
        return value
    fut = pool.submit(fn, *data, path)

    def keep(f):
        if not f.cancelled() and f.exception() is None:
            _file_keep(k, path, f.result())

    fut.add_done_callback(keep)
    return fut


def speed_curve_figure(p_g, omega_ref, title: str, knee: float | None = None):
    """The speed reference against the generated power, as in Figs. 3.5 and 5.1.

    Parameters
    ----------
    p_g : array_like
        Generated power [pu].
    omega_ref : array_like
        Speed reference [pu].
    title : str
        The title.
    knee : float, optional
        The power [pu] from which the reference is 1.0 pu, marked.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    ax.plot(p_g, omega_ref, lw=2)
    if knee is not None:
        ax.axvline(knee, color="0.6", ls="--", lw=1)
        ax.annotate(f"1.0 pu from P_g = {knee:.3f} pu", (knee, 1.0), xytext=(10, -30),
                    textcoords="offset points", arrowprops={"arrowstyle": "->"})
    ax.set_xlabel("generated power P_g [pu]")
    ax.set_ylabel("speed reference ω_ref [pu]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.set_xlim(0, 1)
    return fig


def cp_surface_figure(surface, betas=(0, 2, 3.3, 4, 6, 8, 10, 15), lam=None):
    """Power-coefficient curves c_p(lambda) at fixed pitch angles, as in Fig. 6.2.

    Parameters
    ----------
    surface : callable
        The c_p surface, ``surface(lam, beta)`` (:func:`~wtcontrol.models.aero.analytic_surface`).
    betas : sequence of float
        The pitch angles of the curves [deg].
    lam : array_like, optional
        The tip-speed ratios [-] (default 1-16).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    lam = np.linspace(1.0, 16.0, 300) if lam is None else lam
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for b in betas:
        ax.plot(lam, surface(lam, b), label=f"β = {b:g}°")
    ax.set_xlabel("tip-speed ratio λ [-]")
    ax.set_ylabel("power coefficient c_p [-]")
    ax.set_ylim(0, 0.55)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(f"c_p(λ, β): {surface.name}")
    return fig


def demo_figure(res, wind_t, wind_v, title: str = "Sec. 5.2 demonstration (cf. Fig. 5.2)"):
    """The Sec. 5.2 demonstration as in Fig. 5.2: wind, c_p and pitch; speed, reference and power.

    Parameters
    ----------
    res : Result
        The run (signals ``beta``, ``c_p``, ``omega``, ``omega_ref``, ``P_g``).
    wind_t : array_like
        The wind's times [s].
    wind_v : array_like
        The wind speed [m/s].
    title : str
        The title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure, two panels.
    """
    fig, axes = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    ax = axes[0]
    ax.plot(wind_t, wind_v, color="tab:blue", label="wind speed [m/s]")
    ax.plot(res.t, res["beta"], color="tab:red", label="pitch β [deg]")
    ax.set_ylabel("m/s, deg")
    ax2 = ax.twinx()
    ax2.plot(res.t, res["c_p"], color="tab:green", label="c_p [-]")
    ax2.set_ylabel("c_p [-]")
    ax2.set_ylim(0, 0.6)
    lines = ax.get_lines() + ax2.get_lines()
    ax.legend(lines, [ln.get_label() for ln in lines], loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title(title)
    ax = axes[1]
    ax.plot(res.t, res["omega"], label="rotor speed ω [pu]")
    ax.plot(res.t, res["omega_ref"], ls="--", label="reference ω_ref [pu]")
    ax.plot(res.t, res["P_g"], label="power P_g [pu]")
    for ev in res.events:
        ax.axvline(ev["t"], color="k", lw=0.8, ls=":")
        ax.annotate(ev["kind"], (ev["t"], 0.1), rotation=90, fontsize=8, ha="right")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("pu")
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_xlim(wind_t[0], wind_t[-1])
    return fig


def traces_figure(results: dict, signal: str, ylabel: str, title: str = "",
                  scale: float = 1.0, reference: dict | None = None):
    """One signal from several labelled results, for instance the frequency under each regulator.

    Parameters
    ----------
    results : dict
        Label to :class:`~wtcontrol.simulation.Result`.
    signal : str
        The signal plotted.
    ylabel : str
        The axis label, with the unit.
    title : str
        The title.
    scale : float
        A factor on the signal (a unit change).
    reference : dict, optional
        Label to (level, line style) of horizontal reference lines.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for label, res in results.items():
        ax.plot(res.t, res[signal] * scale, lw=1.1, label=label)
    for label, (y, style) in (reference or {}).items():
        ax.axhline(y, ls=style, color="0.5", lw=0.8)
        ax.annotate(label, (0, y), fontsize=7, color="0.4")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=3)
    return fig
