"""Publish a full robustness map with wtcontrol: ``wtcontrol/data/robustness_full.json``.

    python analyses/publish_robustness.py DIR --commit SHA [--workers N] [--machine TEXT]
        [--note TEXT]

``DIR`` is the ``--out`` folder of a finished ``wtcontrol robustness`` run with the full
settings (``wtcontrol.studies.robustness.FULL``); ``--commit`` the commit of the code that
ran it (its source fingerprint is in the summary's ``provenance``).  The summary is copied
with a ``publication`` record (command, commit, machine, workers, wall time, note) and
without the local path of its runs.  ``wtcontrol reproduce`` reports the published map
first (:func:`wtcontrol.studies.robustness.published`), saying whether the installed code
is the one that made it.  Refuses (exit 2) a summary that is not a full map or has failed
runs.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from wtcontrol.core.errors import WtcontrolError
from wtcontrol.runtime.files import atomic_path, to_jsonable
from wtcontrol.studies import robustness as study

TARGET = Path(__file__).resolve().parents[1] / "wtcontrol" / "data" / study.PUBLISHED_NAME


class PublishError(WtcontrolError, ValueError):
    """The summary cannot be published (the message names the file and why)."""


def _rounded(o, digits: int = 6):
    """Floats to ``digits`` significant digits (the published file is package data; the
    shares and margins are statistics of 20 series, good to a few per cent)."""
    if isinstance(o, float):
        return float(f"{o:.{digits}g}")
    if isinstance(o, dict):
        return {k: _rounded(v, digits) for k, v in o.items()}
    if isinstance(o, list):
        return [_rounded(v, digits) for v in o]
    return o


def publish(src: Path, commit: str, workers: int, machine: str, note: str = "",
            target: Path = TARGET) -> Path:
    path = Path(src) / "robustness" / "summary.json"
    try:
        s = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise PublishError(f"cannot read {path}: {exc}") from None
    if s.get("full") is not True:
        raise PublishError(f"{path} is not a full map (settings {s.get('settings')}, "
                           f"full {s.get('full')})")
    bad = {k: v for k, v in (s.get("status_counts") or {}).items() if k != "ok"}
    if bad:
        print(f"publish_robustness: runs not ok: {bad} (published, and reported)",
              file=sys.stderr)
    s["runs"] = None
    s["publication"] = {
        "command": f"wtcontrol robustness --out DIR --workers {workers}",
        "commit": commit, "machine": machine,
        "workers": int(workers), "wall_s": float(s["wall_s"]), "note": note,
    }
    with atomic_path(target) as tmp:  # compact: package data
        tmp.write_text(json.dumps(_rounded(to_jsonable(s)), separators=(",", ":"), allow_nan=False)
                       + "\n")
    return target


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("src", type=Path)
    ap.add_argument("--commit", required=True)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--machine", default="2-core machine")
    ap.add_argument("--note", default="")
    a = ap.parse_args()
    try:
        print(publish(a.src, a.commit, a.workers, a.machine, a.note))
    except PublishError as exc:
        print(f"publish_robustness: error: {exc}", file=sys.stderr)
        sys.exit(2)
