"""A sweep's finished case files kept between runs in the user cache.

:func:`wtcontrol.runs.sweep.run_sweep` skips the cases whose result file is in its output
folder and was made by this code (its source fingerprint); a new output folder -- a second
``wtcontrol reproduce --out other`` -- ran every case again.  :func:`reused_cases` puts the
sweep's finished cases of earlier runs into the output folder before the sweep, as
single-case files (so it skips them), and keeps the records of its new ones after (read
from its batch files), one file a case, in the fingerprint's cache folder
(:mod:`wtcontrol.runtime.results`)::

    <root>/v1-<fingerprint>/cases/sweep-<name>/<case-id>.json

The case id hashes the case's resolved inputs (the scenario, its wind settings and every
factor), the folder the source fingerprint: a file there is the result this code gives
that case.  Each file put into the output folder is a hard link where the two folders
share a file system (the sweep replaces its files by renaming, never writes into one), else
a copy; only records of finished cases (not ``error``) made by this code are kept.
"""

from __future__ import annotations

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


def _finished(rec: Any, fingerprint: str) -> bool:
    """A record of a finished case (not ``error``) made by the code of ``fingerprint``."""
    from .sweep import ERROR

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
    from ..runtime.cache import fingerprint

    info: dict[str, Any] = {"cached": 0}
    if not stored.enabled():
        yield info
        return
    ids = list(ids)
    keep = stored.folder() / f"sweep-{name}"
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
        from ..runtime.files import write_json_atomic
        from .sweep import _read_records

        fp = fingerprint()
        new = 0
        todo = [cid for cid in ids if f"{cid}.json" not in have]
        # every case came from the cache: nothing to keep, the folder is not read again
        records = _read_records(Path(out_dir)) if todo else {}
        for cid in todo:
            fname = f"{cid}.json"
            rec = records.get(cid)
            if rec is not None and _finished(rec, fp):
                try:
                    write_json_atomic(keep / fname, rec)
                    new += 1
                except OSError:
                    pass
        stored.tally(f"sweep-{name}", computed=new)
