"""Finished case results kept between runs: what this code computed once is not computed again.

A second ``wtcontrol reproduce`` runs the same cases with the same code: their results
cannot have changed.  This cache keeps each finished case's result under the folder of the
source fingerprint (:func:`wtcontrol.runtime.cache.cache_dir`), so that an edit to any
wtcontrol file, or an upgrade of numba, numpy or Python, starts an empty one::

    <root>/v1-<fingerprint>/cases/<kind>/<key>.pkl

or, with ``WTCONTROL_RESULT_DIR`` set (:mod:`wtcontrol.runtime.settings`: results on a
project disk, or a test session's own folder), ``<that folder>/v1-<fingerprint>/cases/...``;
:func:`folder` gives the ``cases`` folder in use.

``<key>`` hashes the case's full inputs (:func:`key`: the pickled scenario, with its wind
series and parameter overrides, and whatever else the caller passes).  A file is written
atomically (a temporary file renamed over the target), so a killed run leaves no partial
entry; an unreadable entry counts as missing.

Off (every case computed, nothing read or written) with ``WTCONTROL_RESULT_CACHE=0``
(:mod:`wtcontrol.runtime.settings`) or inside :func:`disabled` (``wtcontrol reproduce
--fresh``).  :func:`counts` says how many results of each kind came from the cache and how
many were computed in this process, for the report.

Besides single results, :func:`cached_folder` keeps a whole study -- its return value with
the bytes of every file it wrote into its own folder -- as one entry (``wtcontrol
reproduce``'s stability, Ch. 7 and grid-code stages), and :mod:`wtcontrol.plotting` keeps
drawn figures (kind ``figures``, keyed by the pickled data they plot) so that a figure of
unchanged data is copied rather than drawn again.

Only for results that depend on nothing but the inputs hashed and the wtcontrol source:
a case that reads a user's file (a turbine TOML given by path, a wind CSV) is not cached by
its callers (:func:`cacheable_paths`).
"""

from __future__ import annotations

import hashlib
import os
import pickle
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any

__all__ = ["key", "load", "store", "enabled", "disabled", "counts", "tally", "cacheable_paths",
           "folder", "cached_folder", "MISSING", "KIND_DIR", "FORMAT"]

#: the cache kind (:func:`wtcontrol.runtime.cache.cache_dir`) that holds every entry
KIND_DIR = "cases"
#: bump when the entry format changes
FORMAT = 1

MISSING = object()
"""What :func:`load` returns for a result not in the cache."""

_STATE: dict[str, Any] = {"off": 0}
_COUNTS: dict[str, dict[str, int]] = {}


def enabled() -> bool:
    """Whether results are read from and written to the cache.

    Returns
    -------
    bool
        False inside :func:`disabled` or with ``WTCONTROL_RESULT_CACHE`` off; else True.
    """
    from .settings import settings

    return _STATE["off"] == 0 and settings().result_cache


@contextmanager
def disabled():
    """Compute every case inside this block (nothing read from or written to the cache).

    Yields
    ------
    None
        The block runs with the cache off; it is on again after it (unless turned off
        outside).
    """
    _STATE["off"] += 1
    try:
        yield
    finally:
        _STATE["off"] -= 1


def key(*inputs: Any) -> str:
    """The key of a result from its full inputs.

    Parameters
    ----------
    *inputs : Any
        Everything the result depends on besides the wtcontrol source (picklable: the
        scenario, with its wind series, and the options of the run).

    Returns
    -------
    str
        24 hex characters of the SHA-256 of the pickled inputs.  Equal inputs built the
        same way give the same key; two pickles that differ only in how they share objects
        give two keys (a case computed again, never a wrong result).
    """
    blob = pickle.dumps((FORMAT, inputs), protocol=4)
    return hashlib.sha256(blob).hexdigest()[:24]


def folder() -> Path:
    """The folder of finished case results under the current source fingerprint (created).

    Returns
    -------
    pathlib.Path
        ``<user cache>/v1-<fingerprint>/cases``, or the same under ``WTCONTROL_RESULT_DIR``
        when that is set.
    """
    from .cache import LAYOUT_VERSION, cache_dir, fingerprint
    from .settings import settings

    top = settings().result_dir
    if top is None:
        return cache_dir(KIND_DIR)
    d = top / f"{LAYOUT_VERSION}-{fingerprint()}" / KIND_DIR
    d.mkdir(parents=True, exist_ok=True)
    return d


def _path(kind: str, k: str) -> Path:
    if not kind or "/" in kind or kind.startswith("."):
        raise ValueError(f"result kind must be a plain folder name, got {kind!r}")
    d = folder() / kind
    d.mkdir(parents=True, exist_ok=True)
    return d / f"{k}.pkl"


def _count(kind: str, what: str) -> None:
    c = _COUNTS.setdefault(kind, {"cached": 0, "computed": 0})
    c[what] += 1


def load(kind: str, k: str, count: bool = True) -> Any:
    """The result stored under ``k``, or :data:`MISSING`.

    Counts a hit as ``cached`` (:func:`counts`); a miss is counted when its result is
    stored (:func:`store`).

    Parameters
    ----------
    kind : str
        The kind of result, a plain folder name (``"scenario"``).
    k : str
        Its key (:func:`key`).
    count : bool
        Count a hit (default); False for a caller that counts it later (:func:`tally`),
        in the stage that uses it.

    Returns
    -------
    Any
        The stored result; :data:`MISSING` if there is none, it cannot be read, or the
        cache is off.
    """
    if not enabled():
        return MISSING
    try:
        with open(_path(kind, k), "rb") as fh:
            got = pickle.load(fh)
    except (OSError, EOFError, pickle.UnpicklingError, AttributeError, ImportError,
            ValueError, TypeError):
        return MISSING
    if count:
        _count(kind, "cached")
    return got


def store(kind: str, k: str, value: Any) -> None:
    """Keep ``value`` under ``k`` (atomically; nothing when the cache is off).

    Counts it as ``computed`` (:func:`counts`), whether or not the cache is on.

    Parameters
    ----------
    kind : str
        The kind of result, a plain folder name.
    k : str
        Its key (:func:`key`).
    value : Any
        The result (picklable).
    """
    _count(kind, "computed")
    if not enabled():
        return
    try:
        path = _path(kind, k)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as fh:
                pickle.dump(value, fh, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except OSError:  # pragma: no cover - a read-only or full cache: computed next time too
        pass


def tally(kind: str, cached: int = 0, computed: int = 0) -> None:
    """Count results of ``kind`` reused or computed elsewhere (a sweep's case files).

    Parameters
    ----------
    kind : str
        The kind of result.
    cached, computed : int, optional
        How many came from the cache, and how many were computed now.
    """
    c = _COUNTS.setdefault(kind, {"cached": 0, "computed": 0})
    c["cached"] += int(cached)
    c["computed"] += int(computed)


def counts() -> dict[str, dict[str, int]]:
    """How many results of each kind came from the cache and were computed, in this process.

    Returns
    -------
    dict of str to dict of str to int
        ``{kind: {"cached": n, "computed": m}}`` (a copy).
    """
    return {k: dict(v) for k, v in _COUNTS.items()}


def _stamps(root: Path, recursive: bool) -> dict[str, int]:
    if not root.is_dir():
        return {}
    return {str(p.relative_to(root)): p.stat().st_mtime_ns
            for p in (root.rglob("*") if recursive else root.glob("*"))
            if p.is_file() and not p.name.startswith(".")}


def cached_folder(kind: str, k: str, root: str | Path, compute, recursive: bool = True) -> Any:
    """A study's result and the files it writes into its own folder, kept as one entry.

    For a study whose output is its return value and the files it writes under ``root``
    (a report section, its figures and tables): on a miss ``compute()`` runs and its result
    is kept with the bytes of every file it wrote or rewrote under ``root``; on a hit those
    files are written again (each atomically) and the kept result is returned, without
    running it.  Counted as one result of ``kind``.

    Parameters
    ----------
    kind : str
        The kind of result, a plain folder name (``"stability"``).
    k : str
        Its key (:func:`key` of everything the study depends on besides the source).
    root : str or pathlib.Path
        The study's own output folder.
    compute : callable
        ``compute()`` runs the study (writing into ``root``) and returns its result.
    recursive : bool
        Whether the files kept are those in ``root``'s subfolders too (default), or only
        those directly in ``root``.

    Returns
    -------
    Any
        The study's result, computed or kept.
    """
    from .files import atomic_path

    root = Path(root)
    got = load(kind, k)
    if got is not MISSING:
        result, files = got
        for name, data in files.items():
            with atomic_path(root / name) as tmp:
                tmp.write_bytes(data)
        return result
    before = _stamps(root, recursive)
    result = compute()
    written = {name: (root / name).read_bytes() for name, t in _stamps(root, recursive).items()
               if before.get(name) != t}
    store(kind, k, (result, written))
    return result


def cacheable_paths(*values: Any) -> bool:
    """Whether none of ``values`` names a file (whose content the key would not cover).

    Parameters
    ----------
    *values : Any
        Inputs that may be file paths (a turbine, a wind given by file).

    Returns
    -------
    bool
        False if a value is a path-like string (with a ``/`` or a file suffix) or a mapping
        with a ``"file"`` entry; True otherwise.
    """
    for v in values:
        if isinstance(v, dict) and "file" in v:
            return False
        if isinstance(v, os.PathLike):
            return False
        if isinstance(v, str) and ("/" in v or os.sep in v or v.endswith((".csv", ".toml"))):
            return False
    return True
