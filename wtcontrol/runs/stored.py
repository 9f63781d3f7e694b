"""A sweep's finished case files kept between runs in the user cache.

:func:`wtcontrol.runs.sweep.run_sweep` skips the cases whose result file is in its output
folder and was made by this code (its source fingerprint); a new output folder -- a second
``wtcontrol reproduce --out other`` -- ran every case again.  :func:`reused_cases` puts the
sweep's finished case files of earlier runs into the output folder before the sweep (so it
skips them) and keeps its new ones after, in the fingerprint's cache folder
(:mod:`wtcontrol.runtime.results`)::

    <root>/v1-<fingerprint>/cases/sweep-<name>/<case-id>.json

The case id hashes the case's resolved inputs (the scenario, its wind settings and every
factor), the folder the source fingerprint: a file there is the result this code gives
that case.  Each file is a hard link where the two folders share a file system (the sweep
replaces its files by renaming, never writes into one), else a copy; only files of
finished cases (not ``error``) made by this code are kept.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

__all__ = ["reused_cases"]


def _put(src: Path, dst: Path) -> bool:
    """``src`` at ``dst`` (a hard link, else an atomic copy); False if it failed."""
    try:
        os.link(src, dst)
        return True
    except FileExistsError:
        return True
    except OSError:
        pass
    tmp = dst.with_name(f".{dst.name}.{os.getpid()}.tmp")
    try:
        shutil.copyfile(src, tmp)
        os.replace(tmp, dst)
        return True
    except OSError:
        tmp.unlink(missing_ok=True)
        return False


def _finished_here(path: Path, fingerprint: str) -> bool:
    from .sweep import ERROR

    try:
        rec = json.loads(path.read_text())
    except (OSError, ValueError):
        return False
    return (isinstance(rec, dict) and rec.get("status") not in (None, ERROR)
            and (rec.get("provenance") or {}).get("fingerprint") == fingerprint)


@contextmanager
def reused_cases(out_dir: str | Path, ids: Iterable[str], name: str) -> Iterator[dict[str, Any]]:
    """Around a sweep: its finished cases of earlier runs of this code put into ``out_dir``.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        The sweep's output folder (``cases/<case-id>.json``).
    ids : iterable of str
        The sweep's case ids.
    name : str
        The sweep's name in the cache (a plain folder name).

    Yields
    ------
    dict
        ``{"cached": n}``: the cases put into ``out_dir`` from the cache (0 when the cache
        is off, :func:`wtcontrol.runtime.results.enabled`).
    """
    from ..runtime import results as stored
    from ..runtime.cache import cache_dir, fingerprint

    info: dict[str, Any] = {"cached": 0}
    if not stored.enabled():
        yield info
        return
    ids = list(ids)
    keep = cache_dir(stored.KIND_DIR) / f"sweep-{name}"
    keep.mkdir(parents=True, exist_ok=True)
    cases = Path(out_dir) / "cases"
    cases.mkdir(parents=True, exist_ok=True)
    have = {e.name for e in os.scandir(keep)}
    present = {e.name for e in os.scandir(cases)}
    for cid in ids:
        fname = f"{cid}.json"
        if fname in have and fname not in present and _put(keep / fname, cases / fname):
            info["cached"] += 1
    stored.tally(f"sweep-{name}", cached=info["cached"])
    try:
        yield info
    finally:
        fp = fingerprint()
        new = 0
        for cid in ids:
            fname = f"{cid}.json"
            src = cases / fname
            if fname not in have and src.exists() and _finished_here(src, fp):
                new += _put(src, keep / fname)
        stored.tally(f"sweep-{name}", computed=new)
