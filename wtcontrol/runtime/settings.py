"""The settings read from the environment: every ``WTCONTROL_*`` variable in one place.

==========================  ======  =========================  ========================================
variable                    type    default                    meaning
==========================  ======  =========================  ========================================
``WTCONTROL_CACHE``         path    ``$XDG_CACHE_HOME/         The user cache: compiled kernels and
                                    wtcontrol``, else          generated modules per source
                                    ``~/.cache/wtcontrol``     fingerprint, the coherent wind fields
                                                               (:mod:`wtcontrol.runtime.cache`).
``WTCONTROL_NO_JIT``        bool    off                        Run the kernels as plain Python instead
                                                               of compiling them with numba (debugging,
                                                               coverage; results equal to rounding).
                                                               Read once, when wtcontrol is imported.
``WTCONTROL_PRECOMPILE``    bool    on                         Start the cold-start helper process that
                                                               compiles the shared integrator while a
                                                               command compiles its system, and let one
                                                               process at a time compile each kernel
                                                               while the others wait for it
                                                               (:mod:`wtcontrol.runtime.precompile`).
``WTCONTROL_RESULT_CACHE``  bool    on                         Reuse the finished case results this
                                                               code computed before (the user cache's
                                                               ``cases`` folder,
                                                               :mod:`wtcontrol.runtime.results`).
``WTCONTROL_RESULT_DIR``    path    the user cache's ``cases`` Where those results are kept instead
                                    folder                     (a project disk, a test session's own
                                                               folder); a subfolder per source
                                                               fingerprint, not pruned.
==========================  ======  =========================  ========================================

A boolean is ``1``, ``true``, ``yes`` or ``on`` for on and ``0``, ``false``, ``no`` or ``off``
for off (any case, spaces ignored); unset or empty means the default.  Any other value is an
error (:class:`SettingsError`) naming the variable, the value and what it accepts -- a typo
never silently means the opposite.  The walk-through notebooks read ``WTCONTROL_QUICK`` (``1``:
shorter runs) themselves; the package does not.

:func:`settings` reads the environment when it is called (a helper process changes its own
``WTCONTROL_PRECOMPILE``), so a value set with :data:`os.environ` counts from the next call on.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from ..core.errors import EXIT_INPUT, WtcontrolError

__all__ = ["SETTINGS", "Setting", "Settings", "SettingsError", "settings"]

_TRUE = ("1", "true", "yes", "on")
_FALSE = ("0", "false", "no", "off")


class SettingsError(WtcontrolError, ValueError):
    """A ``WTCONTROL_*`` environment variable has a value it does not accept."""

    exit_code = EXIT_INPUT


@dataclass(frozen=True)
class Setting:
    """One environment variable: its name, type, default and meaning (for the docs).

    Parameters
    ----------
    env : str
        The variable's name (``"WTCONTROL_CACHE"``).
    field : str
        The attribute of :class:`Settings` it sets.
    kind : str
        Its type as the docs name it (``"path"``, ``"bool"``).
    default : str
        The value without it, in words.
    meaning : str
        What it does.
    """

    env: str
    field: str
    kind: str
    default: str
    meaning: str


SETTINGS: tuple[Setting, ...] = (
    Setting("WTCONTROL_CACHE", "cache", "path",
            "$XDG_CACHE_HOME/wtcontrol, else ~/.cache/wtcontrol",
            "the user cache (compiled kernels, generated modules, wind fields)"),
    Setting("WTCONTROL_NO_JIT", "no_jit", "bool", "off",
            "run the kernels as plain Python instead of compiling them with numba"),
    Setting("WTCONTROL_PRECOMPILE", "precompile", "bool", "on",
            "start the cold-start helper that compiles the shared integrator, and compile "
            "each kernel in one process at a time"),
    Setting("WTCONTROL_RESULT_CACHE", "result_cache", "bool", "on",
            "reuse the finished case results this code computed before"),
    Setting("WTCONTROL_RESULT_DIR", "result_dir", "path", "the user cache's cases folder",
            "where the finished case results are kept"),
)
"""The variables :func:`settings` reads, in the order of the table above."""


@dataclass(frozen=True)
class Settings:
    """The ``WTCONTROL_*`` settings of this process (see the module docstring).

    Parameters
    ----------
    cache : pathlib.Path
        The user cache's root folder (``WTCONTROL_CACHE``).
    no_jit : bool
        Kernels run as plain Python (``WTCONTROL_NO_JIT``).
    precompile : bool
        The cold-start helper may be started (``WTCONTROL_PRECOMPILE``).
    result_cache : bool
        Finished case results are reused (``WTCONTROL_RESULT_CACHE``).
    result_dir : pathlib.Path or None
        Where they are kept (``WTCONTROL_RESULT_DIR``); None for the user cache's folder.
    """

    cache: Path
    """The user cache's root folder (``WTCONTROL_CACHE``), user home expanded."""
    no_jit: bool
    """Kernels run as plain Python (``WTCONTROL_NO_JIT``)."""
    precompile: bool
    """The cold-start helper may be started (``WTCONTROL_PRECOMPILE``)."""
    result_cache: bool = True
    """Finished case results are reused (``WTCONTROL_RESULT_CACHE``)."""
    result_dir: Path | None = None
    """Where they are kept (``WTCONTROL_RESULT_DIR``); None: the user cache's folder."""


def _bool(env: Mapping[str, str], name: str, default: bool) -> bool:
    raw = env.get(name)
    if raw is None or not raw.strip():
        return default
    v = raw.strip().lower()
    if v in _TRUE:
        return True
    if v in _FALSE:
        return False
    raise SettingsError(f"environment variable {name}={raw!r}: expected one of "
                        f"{', '.join(_TRUE)} (on) or {', '.join(_FALSE)} (off), or unset")


def _folder(env: Mapping[str, str], name: str) -> Path | None:
    raw = env.get(name)
    if raw and raw.strip():
        path = Path(raw.strip()).expanduser()
        if path.exists() and not path.is_dir():
            raise SettingsError(f"environment variable {name}={raw!r}: {path} exists "
                                "and is not a folder")
        return path
    return None


def _cache(env: Mapping[str, str]) -> Path:
    path = _folder(env, "WTCONTROL_CACHE")
    if path is not None:
        return path
    xdg = env.get("XDG_CACHE_HOME")
    return (Path(xdg).expanduser() if xdg else Path.home() / ".cache") / "wtcontrol"


def settings(environ: Mapping[str, str] | None = None) -> Settings:
    """The settings read from the environment now.

    Parameters
    ----------
    environ : mapping of str to str, optional
        The environment to read (default :data:`os.environ`).

    Returns
    -------
    Settings
        The user cache's folder, whether the kernels run uncompiled, whether the
        cold-start helper may start, whether finished case results are reused and where.

    Raises
    ------
    SettingsError
        If a variable has a value it does not accept (a boolean that is none of the words
        above, a cache or result path that is a file), naming the variable and the value.

    Examples
    --------
    >>> from wtcontrol.runtime.settings import settings
    >>> s = settings({"WTCONTROL_CACHE": "/tmp/wt-cache", "WTCONTROL_PRECOMPILE": "off"})
    >>> str(s.cache), s.no_jit, s.precompile
    ('/tmp/wt-cache', False, False)
    """
    env = os.environ if environ is None else environ
    return Settings(cache=_cache(env),
                    no_jit=_bool(env, "WTCONTROL_NO_JIT", False),
                    precompile=_bool(env, "WTCONTROL_PRECOMPILE", True),
                    result_cache=_bool(env, "WTCONTROL_RESULT_CACHE", True),
                    result_dir=_folder(env, "WTCONTROL_RESULT_DIR"))
