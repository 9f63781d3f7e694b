"""Judgement rules: what a word of the thesis means as a number, in one place.

Every claim of Chapters 6 and 8 compares something: a frequency, an energy, a pitch angle.
A comparison counts only beyond a stated threshold, and each threshold here has a name, a
value with its unit and its source (a public document, or "chosen" with the reason).  The
claims of :mod:`wtcontrol.studies.ch6_island` (and through them those over wind series,
:mod:`wtcontrol.studies.ch6_statistics`, and the robustness map) are built from the rule
functions below; each returns the rule as an expression over named values, so the claim
checker (:mod:`wtcontrol.studies.claims`) can recompute the verdict from the numbers shown.

Frequency measures (the names the rules use; every one from the frequency record f(t)):

* **peaks** -- the highs, max f - 50 Hz, read as the zenith max f (``*_zen`` [Hz]);
* **dips** -- the lows, 50 Hz - min f, read as the nadir min f (``*_nad`` [Hz]);
* **largest deviation** -- max |f - 50 Hz| (``*_max`` [Hz]);
* **smoothness** -- the standard deviation of f over the run (``*_std`` [mHz]).

The thesis's words and the rules they map to (:data:`WORDS`):

=====================================================  ======================================
thesis's words                                         rule
=====================================================  ======================================
"better", "worse", "preferable", "smoother",           :func:`smoother`: std and largest
"reduced", "larger excursions", "slightly",            deviation both lower beyond the
"marginally", "somewhat", "tends to"                   resolution (:data:`F_RESOLUTION`)
"clearly", "distinctly", "significantly",              :func:`smoother` with ``clearly``:
"obvious", "evident", "effectively"                    besides, std at most (1 - 0.2) of the
                                                       other's (:data:`CLEARLY`)
"higher peaks", "lower apexes"                         :func:`peaks_lower` on the highs
"larger dips", "mitigates the dips"                    :func:`dips_shallower` on the lows
"almost identical", "very similar", "comparable"       :func:`similar`: std and largest
                                                       deviation not clearly different
"about X Hz"                                           :func:`about` within :data:`ABOUT_HZ`
=====================================================  ======================================

The words "slightly", "marginally", "somewhat" state a direction with a small size: they are
judged on the direction beyond the resolution (a difference a compliant meter resolves),
not on an upper bound of the size.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = [
    "Threshold", "F_RESOLUTION", "STD_RESOLUTION", "CLEARLY", "ENERGY_RESOLUTION",
    "ABOUT_HZ", "ABOUT_REL", "UNPITCHED_DEG", "SPEED_VERY_LITTLE_PU", "SEED_CONFIDENT",
    "P_RESOLUTION", "EVENT_MIN_S", "MAIN_SHARE",
    "THRESHOLDS", "WORDS", "evaluate", "decimals", "smoother", "peaks_lower",
    "dips_shallower", "lower", "similar", "about", "rules_table",
]


@dataclass(frozen=True)
class Threshold:
    """A named threshold of a comparison, with its unit and where it comes from.

    Parameters
    ----------
    name : str
        The threshold's name.
    value : float
        Its value [unit].
    unit : str
        Its unit.
    source : str
        Where it comes from (a published number, or the reason for our choice).
    kind : str
        ``"source"`` (a published number) or ``"chosen"`` (ours).
    """

    name: str
    value: float
    unit: str
    source: str
    kind: str = "source"

    def describe(self) -> str:
        """The threshold in one line: name, value, unit and source.

        Returns
        -------
        str
            ``"name: value unit (source)"``, "our choice: " before a chosen one's reason.
        """
        v = f"{self.value:g} {self.unit}".strip()
        return f"{self.name}: {v} ({'our choice: ' if self.kind == 'chosen' else ''}" \
               f"{self.source})"


#: a frequency difference (peak, dip, largest deviation) counts only above this [Hz]
F_RESOLUTION = Threshold(
    "frequency resolution", 0.010, "Hz",
    "the measuring accuracy of ±10 mHz required of frequency measurements for FCR "
    "(Nordic TSOs, Technical Requirements for Frequency Containment Reserve Provision in the "
    "Nordic Synchronous Area, v1.1 2025, §4.1-4.2): a smaller difference between two runs "
    "could not be told apart by a compliant meter")
#: a difference of frequency standard deviations counts only above this [mHz]
STD_RESOLUTION = Threshold(
    "frequency-std resolution", 10.0, "mHz",
    "the same ±10 mHz accuracy: the standard deviation is a seminorm, so a measuring error "
    "bounded by 10 mHz changes it by at most 10 mHz (|std(f + e) - std(f)| <= std(e) <= "
    "max |e|)")
#: "clearly", "distinctly", "significantly": std at most (1 - value) of the other's
CLEARLY = Threshold(
    "clearly", 0.20, "of the larger std",
    "a fifth: a difference of the curve's spread that reads as plain between two traces on "
    "the same axes rather than as a detail; the thesis gives no number for its 'clearly', "
    "'distinctly' and 'significantly', which it reads off its figures", kind="chosen")
#: an energy-yield difference counts only above this [percentage points]
ENERGY_RESOLUTION = Threshold(
    "energy resolution", 0.5, "pp",
    "half a unit of the thesis's Tables 6.2 and 6.3, which give whole per cent: a smaller "
    "difference would not show in them")
#: "about X Hz": within this of X [Hz]
ABOUT_HZ = Threshold(
    "about (frequency)", 0.1, "Hz",
    "one unit of the last digit the thesis gives (49.6 Hz, 49.9 Hz, read off its figures)",
    kind="chosen")
#: "about X" for a pitch angle: within this fraction of X
ABOUT_REL = Threshold(
    "about (pitch angle)", 0.25, "of the value",
    "the thesis reads its maximum pitch angles (6°, 10°) off its figures; a quarter allows "
    "for our synthetic wind's different gusts", kind="chosen")
#: "the blades stay unpitched": max pitch below this [deg]
UNPITCHED_DEG = Threshold(
    "unpitched", 0.05, "deg",
    "a twentieth of a degree, far below the 1° offsets the thesis compares", kind="chosen")
#: "differs very little" for the rotor speed [pu]
SPEED_VERY_LITTLE_PU = Threshold(
    "rotor speed 'very little'", 0.05, "pu",
    "5 % of rated speed, a tenth of the 0.5 pu speed range of the speed curve (Sec. 5.1)",
    kind="chosen")
#: a claim over wind series "holds with confidence" in at least this share of them
SEED_CONFIDENT = Threshold(
    "holds with confidence", 0.90, "of the series",
    "nine series in ten: the thesis's one series would then have shown the claim with "
    "probability 0.9; at or below one in ten the claim does not hold", kind="chosen")

#: an active-power difference counts only above this fraction of the rated power
P_RESOLUTION = Threshold(
    "power resolution", 0.005, "of rated power",
    "the ±0.5 % of rated power to which the active power of a unit of 10 MW or more is "
    "measured (Nordic TSOs, Technical Requirements for FCR Provision, v1.1 2025, §4): 0.3 MW "
    "for the 60 MW farm")
#: a wrong-way push counts as an event only if it lasts at least this [s]
EVENT_MIN_S = Threshold(
    "event duration", 1.0, "s",
    "the default time constant T_FME of the frequency-measurement model of the same "
    "requirements (§4.4): a shorter excursion is filtered out of what the unit measures")
#: "the main component": more than this share of the smoothing
MAIN_SHARE = Threshold(
    "main component", 0.5, "of the improvement",
    "more than half of the regulator's reduction of the frequency std against MPPT at the "
    "same offset (Ch. 8's 'main component')", kind="chosen")

THRESHOLDS = (F_RESOLUTION, STD_RESOLUTION, CLEARLY, ENERGY_RESOLUTION, ABOUT_HZ, ABOUT_REL,
              UNPITCHED_DEG, SPEED_VERY_LITTLE_PU, SEED_CONFIDENT, P_RESOLUTION, EVENT_MIN_S,
              MAIN_SHARE)

#: the thesis's words -> the rule that judges them (module docstring)
WORDS = {
    "better": "smoother", "worse": "smoother", "preferable": "smoother",
    "smoother": "smoother", "reduced": "smoother", "larger excursions": "smoother",
    "slightly": "smoother", "marginally": "smoother", "somewhat": "smoother",
    "tends to": "smoother",
    "clearly": "clearly smoother", "distinctly": "clearly smoother",
    "significantly": "clearly smoother", "obvious": "clearly smoother",
    "evident": "clearly smoother", "effectively": "clearly smoother",
    "higher peaks": "peaks_lower", "lower apexes": "peaks_lower",
    "larger dips": "dips_shallower", "mitigates the dips": "dips_shallower",
    "almost identical": "similar", "very similar": "similar", "comparable": "similar",
    "about": "about",
}

_SAFE = {"abs": abs, "min": min, "max": max, "all": all, "any": any, "len": len,
         "True": True, "False": False, "None": None}


def evaluate(rule: str, values: Mapping[str, Any]) -> Any:
    """The value of a rule on given values: the evaluator of the claim checker.

    Parameters
    ----------
    rule : str
        A Python expression over the names of ``values``; ``abs``, ``min``, ``max``, ``all``,
        ``any`` and ``len`` are allowed, no other built-in.
    values : mapping of str to Any
        The values, by name.

    Returns
    -------
    Any
        The expression's value (True / False, or a verdict's text).
    """
    return eval(_compiled(rule), {"__builtins__": {}, **_SAFE}, dict(values))  # noqa: S307


@functools.lru_cache(maxsize=1024)
def _compiled(rule: str):
    """``rule`` compiled once (a claim's rule is evaluated on many series)."""
    return compile(rule, "<rule>", "eval")


def decimals(rule: str, values: Mapping[str, float], base: Mapping[str, int],
             most: int = 6) -> dict[str, int]:
    """The decimals to show each value with so that the rule gives the same verdict on them.

    Each value gets ``base[name]`` decimals at least and ``most`` at most, such that ``rule``
    read on the values as shown gives its verdict on the exact values: a reader checking the
    table comes to the same verdict.

    Parameters
    ----------
    rule : str
        The rule (:func:`evaluate`).
    values : mapping of str to float
        The exact values.
    base : mapping of str to int
        The least decimals per value.
    most : int
        The most decimals of any value.

    Returns
    -------
    dict of str to int
        The decimals per value.
    """
    want = bool(evaluate(rule, values))
    extra = 0
    while True:
        d = {k: min(most, base.get(k, 3) + extra) for k in values}
        shown = {k: round(v, d[k]) if isinstance(v, float) else v for k, v in values.items()}
        if bool(evaluate(rule, shown)) == want or all(x >= most for x in d.values()):
            return d
        extra += 1


def _g(x: float) -> str:
    return f"{x:.10g}"


def lower(a: str, b: str, res: Threshold) -> str:
    """The rule "``a`` lower than ``b`` by more than a resolution".

    Parameters
    ----------
    a : str
        The name of the first value.
    b : str
        The name of the second value.
    res : Threshold
        The resolution.

    Returns
    -------
    str
        The rule, an expression over the names (``"a + res < b"``).
    """
    return f"{a} + {_g(res.value)} < {b}"


def smoother(a: str, b: str, clearly: bool = False) -> str:
    """The rule "run a's frequency smoother than run b's".

    Standard deviation ``{a}_std`` [mHz] lower by more than :data:`STD_RESOLUTION` and largest
    deviation ``{a}_max`` [Hz] lower by more than :data:`F_RESOLUTION`; "clearly" also asks
    the standard deviation to be at most (1 - :data:`CLEARLY`) of b's ("clearly" qualifies the
    curve as a whole, its spread).

    Parameters
    ----------
    a : str
        The prefix of the first run's values (``a`` for ``a_std``, ``a_max`` ...).
    b : str
        The prefix of the second run's values.
    clearly : bool
        Ask for a clearly smoother frequency.

    Returns
    -------
    str
        The rule, an expression over the names.
    """
    r = (f"{lower(f'{a}_std', f'{b}_std', STD_RESOLUTION)} and "
         f"{lower(f'{a}_max', f'{b}_max', F_RESOLUTION)}")
    if clearly:
        r += f" and {a}_std <= {_g(1.0 - CLEARLY.value)} * {b}_std"
    return r


def smoother_note(clearly: bool = False) -> str:
    """The rule of :func:`smoother` in words, for a claim's note."""
    s = (f"lower std (by > {STD_RESOLUTION.value:g} mHz) and lower max |Δf| (by > "
         f"{F_RESOLUTION.value * 1000:g} mHz)")
    if clearly:
        s += f", and std ≤ {1 - CLEARLY.value:.0%} of the other's ('clearly')"
    return s


def peaks_lower(a: str, b: str) -> str:
    """The rule "run a's peaks lower than run b's": a's zenith lower by more than the resolution.

    The zenith ``{a}_zen`` [Hz] is the maximum frequency; it must lie below b's by more than
    :data:`F_RESOLUTION`.

    Parameters
    ----------
    a : str
        The prefix of the first run's values (``a`` for ``a_std``, ``a_max`` ...).
    b : str
        The prefix of the second run's values.

    Returns
    -------
    str
        The rule, an expression over the names.
    """
    return lower(f"{a}_zen", f"{b}_zen", F_RESOLUTION)


def dips_shallower(a: str, b: str) -> str:
    """The rule "run a's dips shallower than run b's": a's nadir higher by more than the resolution.

    The nadir ``{a}_nad`` [Hz] is the minimum frequency; it must lie above b's by more than
    :data:`F_RESOLUTION`.

    Parameters
    ----------
    a : str
        The prefix of the first run's values (``a`` for ``a_std``, ``a_max`` ...).
    b : str
        The prefix of the second run's values.

    Returns
    -------
    str
        The rule, an expression over the names.
    """
    return lower(f"{b}_nad", f"{a}_nad", F_RESOLUTION)


def similar(a: str, b: str, res: Threshold = STD_RESOLUTION) -> str:
    """The rule "a and b not clearly different".

    Apart by at most the resolution or by less than :data:`CLEARLY` of the larger.

    Parameters
    ----------
    a : str
        The name of the first value.
    b : str
        The name of the second value.
    res : Threshold
        The resolution (default :data:`STD_RESOLUTION`).

    Returns
    -------
    str
        The rule, an expression over the names.
    """
    return (f"(abs({a} - {b}) <= {_g(res.value)} or abs({a} - {b}) < "
            f"{_g(CLEARLY.value)} * max({a}, {b}))")


def similar_frequency(a: str, b: str) -> str:
    """Runs ``a`` and ``b`` alike ("almost identical", "very similar"): std and largest
    deviation each not clearly different (:func:`similar`)."""
    return (f"{similar(f'{a}_std', f'{b}_std', STD_RESOLUTION)} and "
            f"{similar(f'{a}_max', f'{b}_max', F_RESOLUTION)}")


def similar_note() -> str:
    return (f"std and max |Δf| each apart by at most the resolution ({STD_RESOLUTION.value:g} "
            f"mHz, {F_RESOLUTION.value * 1000:g} mHz) or by less than {CLEARLY.value:.0%} of the "
            "larger")


def about(x: str, target: float, tol: Threshold, relative: bool = False) -> str:
    """The rule "a value within a tolerance of a target".

    Parameters
    ----------
    x : str
        The name of the value.
    target : float
        The target.
    tol : Threshold
        The tolerance (absolute, or relative to the target).
    relative : bool
        The tolerance is ``tol`` times the target.

    Returns
    -------
    str
        The rule, an expression over the name.
    """
    t = tol.value * abs(target) if relative else tol.value
    return f"abs({x} - {_g(target)}) <= {_g(t)}"


def rules_table() -> str:
    """The thresholds as a Markdown table, for the report.

    Returns
    -------
    str
        One row per threshold: name, value, source.
    """
    lines = ["| threshold | value | kind | source or reason |", "|---|---|---|---|"]
    for t in THRESHOLDS:
        lines.append(f"| {t.name} | {t.value:g} {t.unit} | "
                     f"{'our choice' if t.kind == 'chosen' else 'published'} | {t.source} |")
    return "\n".join(lines)
