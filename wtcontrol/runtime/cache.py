"""Where wtcontrol keeps what it computes once: compiled kernels, generated modules, wind fields.

Everything lives in one versioned folder per *source fingerprint*, outside the package tree
(an installed package is never written to)::

    <root>/v1-<fingerprint>/numba/    numba's on-disk cache of every kernel
    <root>/v1-<fingerprint>/fused/    the generated fused modules (wtcontrol.engine.fused)
    <root>/v1-<fingerprint>/<kind>/   any other cache (e.g. coherent wind fields)

``<root>`` is ``$WTCONTROL_CACHE`` if set, else ``$XDG_CACHE_HOME/wtcontrol``, else
``~/.cache/wtcontrol``.  The fingerprint hashes the text of every source and data file of
the wtcontrol package together with the wtcontrol, numba, numpy and Python versions, so an edit
to any function in any file -- or an upgrade of numba or numpy -- starts a fresh folder:
numba's own ``cache=True`` only notices changes to the file that defines a function, not to
the functions it calls in other files.  It is computed once per process.

Old fingerprint folders are pruned: the :data:`KEEP` most recently used are kept, and so is
every folder used within :data:`IN_USE_S` (a long run, or a second checkout of the project,
may still be loading kernels from it).

A cache whose content depends on far less than the whole package lives in
``<root>/shared/<kind>/`` (:func:`shared_dir`), kept across fingerprints and never pruned: its
files carry their own key.  The coherent wind fields are such a cache -- their key hashes
the modules that make them (``models/wind/field.py``, ``turbulence.py``), the arguments
and the pyconturb, numpy, scipy and pandas versions -- so an edit elsewhere does not make a
sweep recompute every seed's field.  Remove ``<root>`` to clear everything.
"""

from __future__ import annotations

import hashlib
import os
import platform
import shutil
import time
from functools import cache
from pathlib import Path

__all__ = ["fingerprint", "cache_root", "cache_dir", "shared_dir", "prune", "KEEP",
           "IN_USE_S", "LAYOUT_VERSION"]

#: bump when the folder layout changes
LAYOUT_VERSION = "v1"
#: fingerprint folders kept by :func:`prune` (most recently used first)
KEEP = 4
#: a fingerprint folder used within this time [s] is never pruned: a process started before
#: the source changed (a long study, a second checkout of the project, a worker pool) marks
#: its folder only when it starts and may still load kernels from it (chosen: one day)
IN_USE_S = 86400.0

_PACKAGE_DIR = Path(__file__).resolve().parent.parent
#: the files that make up wtcontrol's behaviour: sources and shipped data
_HASHED = (".py", ".csv", ".toml", ".txt")


def _versions() -> str:
    from importlib.metadata import PackageNotFoundError, version

    parts = [f"python={platform.python_version()}", f"impl={platform.python_implementation()}"]
    for dist in ("wtcontrol", "numba", "numpy", "llvmlite"):
        try:
            parts.append(f"{dist}={version(dist)}")
        except PackageNotFoundError:
            parts.append(f"{dist}=none")
    return ";".join(parts)


@cache
def fingerprint() -> str:
    """The source fingerprint: what the compiled kernels and generated modules depend on.

    Computed once per process.

    Returns
    -------
    str
        Hex digest (16 characters) of every wtcontrol source and data file (``.py``,
        ``.csv``, ``.toml``, ``.txt``) and of the versions of wtcontrol, numba, llvmlite,
        numpy and Python.
    """
    h = hashlib.sha256()
    h.update(_versions().encode())
    for path in sorted(_PACKAGE_DIR.rglob("*")):
        if path.suffix not in _HASHED or "__pycache__" in path.parts or not path.is_file():
            continue
        h.update(b"\0" + path.relative_to(_PACKAGE_DIR).as_posix().encode() + b"\0")
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def cache_root() -> Path:
    """The folder that holds every fingerprint folder.

    Returns
    -------
    pathlib.Path
        ``$WTCONTROL_CACHE`` if set (:mod:`wtcontrol.runtime.settings`), else
        ``$XDG_CACHE_HOME/wtcontrol``, else ``~/.cache/wtcontrol`` (not created here).
    """
    from .settings import settings

    return settings().cache


_PRUNED: set[Path] = set()


def cache_dir(kind: str) -> Path:
    """The folder for cache ``kind`` under the current fingerprint (created).

    The first call per process also marks the fingerprint folder as used and prunes old
    ones (:func:`prune`).

    Parameters
    ----------
    kind : str
        A plain folder name, e.g. ``"numba"`` or ``"fused"``.

    Returns
    -------
    pathlib.Path
        ``<root>/v1-<fingerprint>/<kind>/``.

    Raises
    ------
    ValueError
        If ``kind`` is empty, contains ``/`` or starts with a dot.
    """
    if not kind or "/" in kind or kind.startswith("."):
        raise ValueError(f"cache kind must be a plain folder name, got {kind!r}")
    top = cache_root() / f"{LAYOUT_VERSION}-{fingerprint()}"
    d = top / kind
    d.mkdir(parents=True, exist_ok=True)
    root = cache_root()
    if root not in _PRUNED:
        _PRUNED.add(root)
        try:
            os.utime(top)  # mark as used, for pruning
        except OSError:  # pragma: no cover - read-only cache: nothing to mark
            pass
        prune()
    return d


def shared_dir(kind: str) -> Path:
    """The folder for cache ``kind`` shared by every fingerprint (created; never pruned).

    Only for files whose names carry a key of everything their content depends on.

    Parameters
    ----------
    kind : str
        A plain folder name, e.g. ``"wind"``.

    Returns
    -------
    pathlib.Path
        ``<root>/shared/<kind>/``.

    Raises
    ------
    ValueError
        If ``kind`` is empty, contains ``/`` or starts with a dot.
    """
    if not kind or "/" in kind or kind.startswith("."):
        raise ValueError(f"cache kind must be a plain folder name, got {kind!r}")
    d = cache_root() / "shared" / kind
    d.mkdir(parents=True, exist_ok=True)
    return d


def prune(keep: int = KEEP) -> list[Path]:
    """Remove all but the ``keep`` most recently used fingerprint folders.

    The current folder is always kept, and so is every folder used within
    :data:`IN_USE_S`.

    Parameters
    ----------
    keep : int, optional
        How many folders to keep, the current one included; default :data:`KEEP`.

    Returns
    -------
    list of pathlib.Path
        The folders removed.
    """
    root = cache_root()
    if not root.is_dir():
        return []
    current = f"{LAYOUT_VERSION}-{fingerprint()}"
    entries = [p for p in root.iterdir()
               if p.is_dir() and p.name.startswith("v") and "-" in p.name and p.name != current]
    entries.sort(key=lambda p: p.stat().st_mtime, reverse=True)
    removed = []
    for p in entries[max(keep - 1, 0):]:
        # another process may still be loading from an old folder
        if time.time() - p.stat().st_mtime < IN_USE_S:
            continue
        shutil.rmtree(p, ignore_errors=True)
        removed.append(p)
    return removed
