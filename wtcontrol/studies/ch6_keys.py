"""The case keys of Chapter 6: one string per simulation of the island study
(:mod:`wtcontrol.studies.ch6_island`), read by the claims (:mod:`wtcontrol.studies.ch6_claims`),
the statistics and the robustness map.
"""

from __future__ import annotations

from wtcontrol.core.names import REGULATOR_LABELS
from wtcontrol.runs.scenario import THESIS_OFFSETS

__all__ = ["OFFSETS", "REG_LABEL", "key"]

OFFSETS = THESIS_OFFSETS  # "0°" -> -1 (default controller), "3.3°", "6.0°"
"""The thesis's pitch offsets by label (Sec. 6.3): "0°" (the default controller), "3.3°",
"6.0°" -> beta0 [deg]."""
REG_LABEL = REGULATOR_LABELS
"""The regulators' labels as the thesis writes them (``"p-reg"`` -> ``"P-reg"``)."""


def key(reg, off, wind="normal", case="22%", pitch=True, tag=""):
    """The key of one Ch. 6 case.

    Parameters
    ----------
    reg : str
        The regulator (``"mppt"``, ``"f-reg"``, ``"p-reg"``, ``"c-reg"``).
    off : str
        The pitch offset's label, a key of :data:`OFFSETS` (``"3.3°"``).
    wind : str
        The wind kind (``"normal"`` or ``"extreme"``).
    case : str
        The island's wind share (``"22%"`` or ``"36%"``).
    pitch : bool
        Whether the pitch controller is regulated (Sec. 6.6).
    tag : str
        A suffix that tells variants of the same case apart (``"|setpoint"``).

    Returns
    -------
    str
        ``"<reg>|<off>|<wind>|<case>|pitch"`` (``nopitch`` when not regulated), then ``tag``.
    """
    return f"{reg}|{off}|{wind}|{case}|{'pitch' if pitch else 'nopitch'}{tag}"
