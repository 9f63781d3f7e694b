"""Atomic result files: a run that fails or is interrupted leaves no half-written file.

Each writer writes to a temporary file in the destination folder and renames it over the
target (``os.replace`` is atomic on POSIX and Windows).  The file gets the permissions an
ordinary ``open()`` would give it under the user's umask (``tempfile`` alone makes it
private, ``-rw-------``).  :func:`provenance` is what every result file records about the
code that made it.
"""

from __future__ import annotations

import functools
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["atomic_path", "write_json_atomic", "write_text_atomic", "write_frame_atomic",
           "to_jsonable", "json_number", "provenance", "provenance_line", "file_mode"]


def file_mode() -> int:
    """The mode ``open()`` gives a new file.

    Returns
    -------
    int
        0o666 less the process umask.
    """
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def provenance() -> dict[str, str]:
    """What a result file records about the code that made it.

    Found once per process; every call returns a fresh dict.

    Returns
    -------
    dict of str to str
        ``wtcontrol`` (version), ``fingerprint``
        (:func:`wtcontrol.runtime.cache.fingerprint`) and the versions of ``control``,
        ``numpy``, ``scipy`` and ``python``.
    """
    return dict(_provenance())


@functools.cache
def _provenance() -> dict[str, str]:
    import platform

    import control
    import scipy

    from .. import __version__
    from .cache import fingerprint

    return {"wtcontrol": __version__, "fingerprint": fingerprint(),
            "control": control.__version__, "numpy": np.__version__,
            "scipy": scipy.__version__, "python": platform.python_version()}


def provenance_line() -> str:
    """:func:`provenance` as one line for a Markdown report.

    Returns
    -------
    str
        The versions and the source fingerprint (in backticks) in one sentence.
    """
    p = provenance()
    return (f"wtcontrol {p['wtcontrol']}, source fingerprint `{p['fingerprint']}` "
            f"(python-control {p['control']}, numpy {p['numpy']}, scipy {p['scipy']}, "
            f"Python {p['python']})")


class atomic_path:  # noqa: N801 - used as a context manager like open()
    """A temporary path that replaces ``dest`` when its ``with`` block ends without error.

    ``with atomic_path(dest) as tmp: write(tmp)``: the temporary file is in ``dest``'s
    folder (created if needed); on success it gets the mode of :func:`file_mode` and is
    renamed over ``dest``, on an error it is removed and ``dest`` is left as it was.

    Parameters
    ----------
    dest : str or pathlib.Path
        The file to write.
    """

    def __init__(self, dest: str | Path):
        self.dest = Path(dest)

    def __enter__(self) -> Path:
        self.dest.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=f".{self.dest.name}.", suffix=".tmp",
                                    dir=self.dest.parent)
        os.close(fd)
        self.tmp = Path(name)
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            os.chmod(self.tmp, file_mode())
            os.replace(self.tmp, self.dest)
        else:
            self.tmp.unlink(missing_ok=True)


def to_jsonable(obj: Any) -> Any:
    """``obj`` as strict JSON, the project's one encoder.

    An infinity becomes the string ``"inf"`` or ``"-inf"`` (``float()`` reads it back; an
    infinite gain margin is a result, not a missing value) and NaN ``null``.

    Parameters
    ----------
    obj : Any
        Nested dicts, lists and tuples of numbers, numpy scalars and arrays, paths,
        strings.

    Returns
    -------
    Any
        The same structure with numpy scalars and arrays as Python numbers and lists,
        paths as strings, dict keys as strings and the non-finite floats replaced.

    Examples
    --------
    >>> to_jsonable({"gm": float("inf"), "pm": float("nan"), "n": np.int64(3)})
    {'gm': 'inf', 'pm': None, 'n': 3}
    """
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [to_jsonable(v) for v in obj.tolist()]
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return None if math.isnan(f) else f
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    if isinstance(obj, Path):
        return str(obj)
    return obj


def json_number(v: Any) -> float:
    """A number read back from a file that :func:`to_jsonable` wrote.

    Parameters
    ----------
    v : float, str or None
        The value in the file: a number, ``"inf"``, ``"-inf"`` or ``null`` (None).

    Returns
    -------
    float
        The number; NaN for ``null`` (a file that wrote an infinity as ``null`` reads back
        NaN).

    Examples
    --------
    >>> json_number("inf"), json_number(None), json_number(2)
    (inf, nan, 2.0)
    """
    if v is None:
        return math.nan
    return float(v)


def write_json_atomic(path: str | Path, data: Any, indent: int | None = 2) -> Path:
    """Write ``data`` as JSON, atomically.

    A mapping without a ``"provenance"`` entry gets one (:func:`provenance`), so every
    result file says which code made it.

    Parameters
    ----------
    path : str or pathlib.Path
        The file to write.
    data : Any
        What to write, encoded by :func:`to_jsonable` (strict JSON, indented).
    indent : int or None, optional
        The indentation (default 2); None writes one line, with the standard library's
        compiled encoder (~3x faster than an indented file: for files only programs read,
        such as a sweep's batches of case records).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    if isinstance(data, dict) and "provenance" not in data:
        data = {**data, "provenance": provenance()}
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(to_jsonable(data), indent=indent, allow_nan=False) + "\n")
    return Path(path)


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` to a file, atomically.

    Parameters
    ----------
    path : str or pathlib.Path
        The file to write.
    text : str
        Its content.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def write_frame_atomic(path: str | Path, frame) -> Path:
    """Write a pandas DataFrame as CSV or Parquet (by the suffix), atomically.

    Parameters
    ----------
    path : str or pathlib.Path
        The file to write; ``.parquet`` writes Parquet, any other suffix CSV.
    frame : pandas.DataFrame
        The table, written with its index.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path = Path(path)
    with atomic_path(path) as tmp:
        if path.suffix == ".parquet":
            frame.to_parquet(tmp)
        else:
            frame.to_csv(tmp)
    return path
