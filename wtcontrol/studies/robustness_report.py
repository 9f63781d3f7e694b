"""The robustness map's own report: ``<out>/robustness/robustness.md`` and the
self-contained ``robustness.html`` beside it -- the section of the reproduction report
(:func:`wtcontrol.studies.robustness.report_section`, which the study passes in), readable
alone: what was run, the rules the claims are judged by, every figure with its caption
(links relative to the robustness folder)."""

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


def markdown(res: dict[str, Any], section: str) -> str:
    """The report's Markdown (figure links relative to the robustness folder).

    Parameters
    ----------
    res : dict
        The map's summary (``<out>/robustness/summary.json``).
    section : str
        The map's section of the reproduction report, with figure links relative to the
        robustness folder (:func:`wtcontrol.studies.robustness.report_section` of ``res``
        with ``prefix=""``).

    Returns
    -------
    str
        The header with the provenance, the thresholds of the claims' comparisons, then
        ``section``.
    """
    from wtcontrol.runtime.files import provenance_line
    from wtcontrol.studies.judgement import rules_table

    return (HEADER.format(provenance=provenance_line())
            + "Thresholds of the claims' comparisons:\n\n" + rules_table() + "\n\n" + section)


def write(res: dict[str, Any], out: str | Path, section: str) -> tuple[Path, Path]:
    """Write ``<out>/robustness/robustness.md`` and ``robustness.html``, atomically.

    Parameters
    ----------
    res : dict
        The map's summary.
    out : str or path-like
        The output folder (the report goes into its ``robustness`` folder).
    section : str
        The map's report section (:func:`markdown`).

    Returns
    -------
    tuple of Path
        The Markdown and the HTML file, every figure link checked first.
    """
    from wtcontrol.report import write_report

    return write_report(Path(out) / "robustness", markdown(res, section), stem="robustness",
                        title="wtcontrol robustness map")
