"""The robustness map's own report: ``<out>/robustness/robustness.md`` and the
self-contained ``robustness.html`` beside it -- the section of the reproduction report
(:func:`wtcontrol.studies.robustness.report_section`), readable alone: what was run, the
rules the claims are judged by, every figure with its caption (links relative to the
robustness folder)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

HEADER = """# wtcontrol robustness map

Which conclusions of *A New Wind Turbine Control Method to Smooth Power Generation* (Chalmers
MSc thesis, 2012) survive the parameters the thesis left open, the wind share at which f-reg
overtakes P-reg, and the least deloading with its uncertainty; made with {provenance}.
Each claim at each design point is judged on each pair of synthetic wind series by the
rules of the reproduction report (`wtcontrol/studies/judgement.py`), thresholds below.

"""


def markdown(res: dict[str, Any]) -> str:
    """The robustness report's Markdown.

    Parameters
    ----------
    res : dict
        The robustness map's summary (:func:`wtcontrol.studies.robustness.main`).

    Returns
    -------
    str
        The report, figure links relative to the robustness folder.
    """
    from wtcontrol.runtime.files import provenance_line
    from wtcontrol.studies.judgement import rules_table
    from wtcontrol.studies.robustness import report_section

    return (HEADER.format(provenance=provenance_line())
            + "Thresholds of the claims' comparisons:\n\n" + rules_table() + "\n\n"
            + report_section(res, prefix=""))


def write(res: dict[str, Any], out: str | Path) -> tuple[Path, Path]:
    """Write ``<out>/robustness/robustness.md`` and ``robustness.html``.

    Written atomically, every figure link checked first.

    Parameters
    ----------
    res : dict
        The robustness map's summary.
    out : str or pathlib.Path
        The results folder.

    Returns
    -------
    tuple of pathlib.Path
        The paths of the Markdown and HTML files.

    Raises
    ------
    ReportError
        If a figure link names a missing file.
    """
    from wtcontrol.report import write_report

    return write_report(Path(out) / "robustness", markdown(res), stem="robustness",
                        title="wtcontrol robustness map")
