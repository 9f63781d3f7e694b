"""Claim rows and their checker: every claim has a rule, the numbers it
shows are the ones the rule uses, and its verdict follows from them.

A claim row (:func:`claim`, the Ch. 7 rows, the rows over
seeds of :mod:`wtcontrol.studies.ch6_statistics`) carries, besides its text:

* ``kind`` -- "validation", "calibrated" or "consistency" (:data:`CLAIM_KINDS`); only
  validation rows count in "N of M hold";
* ``values`` -- name -> the number (or word) the rule reads, in the unit the row shows it;
* ``rule`` -- a Python expression over those names (``abs``, ``min``, ``max``, ``all``,
  ``any``, ``len`` allowed) whose value is the verdict: ``holds`` (True / False) or, for a
  row over seeds, its ``verdict`` text;
* ``ours`` -- the text shown, which must show every value.

:func:`check_claim` recomputes the verdict from ``values`` and compares it with the stated
one; checks that each value is shown in ``ours`` (a number in the text equal to the value
at the text's precision; a word as it is; None as "n/a"); and that the verdict is the same
when the rule reads the numbers as shown (rounded), so a reader can check it from the
table.  Strings and None are compared as shown.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from typing import Any

from ..core.errors import WtcontrolError

__all__ = ["CLAIM_KINDS", "check_claim", "check_claims", "claim", "claim_counts", "ClaimError",
           "shown_numbers"]

#: what a claim row is: only validation rows count in "N of M hold"
CLAIM_KINDS = {
    "validation": "a result: our model could have come out otherwise",
    "calibrated": "a target we fitted (it holds by how a parameter was chosen)",
    "consistency": "true by construction of the model (a check that the code does what it "
                   "says)",
}

_SAFE = {"abs": abs, "min": min, "max": max, "all": all, "any": any, "len": len,
         "True": True, "False": False, "None": None}
_NUMBER = re.compile(r"(?<![\w.])[-+−]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


class ClaimError(WtcontrolError, AssertionError):
    """A claim whose rule, shown numbers and verdict do not agree."""


def shown_numbers(text: str) -> list[tuple[float, int]]:
    """Every number in a text, with the decimals it is shown with.

    Parameters
    ----------
    text : str
        The text.

    Returns
    -------
    list of tuple of float and int
        (value, decimals shown) per number, in order.
    """
    out = []
    for m in _NUMBER.finditer(text):
        s = m.group(0).replace("−", "-")
        mant = s.split("e")[0].split("E")[0]
        dec = len(mant.split(".")[1]) if "." in mant else 0
        out.append((float(s), dec))
    return out


def _as_shown(name: str, v: Any, nums: list[tuple[float, int]], text: str):
    """(shown?, the value as shown) for value ``v`` of the row."""
    if v is None:
        return "n/a" in text, None
    if isinstance(v, bool):
        return True, v  # a flag is in the verdict's words, not a number
    if isinstance(v, str):
        return v in text, v
    x = float(v)
    if not math.isfinite(x):
        return ("nan" in text.lower() or "inf" in text.lower()), x
    best = None
    for val, dec in nums:
        if abs(val - x) <= 0.5 * 10.0 ** (-dec) * (1 + 1e-9) + 1e-12 * abs(x):
            if best is None or dec > best[1]:
                best = (val, dec)
    if best is None:
        return False, x
    return True, best[0]


def check_claim(c: Mapping[str, Any]) -> list[str]:
    """The problems of one claim row: kind, rule, shown values and verdict checked.

    The checks are the module's: the verdict recomputed from ``values``, every value shown in
    ``ours`` at the text's precision, and the same verdict on the numbers as shown.

    Parameters
    ----------
    c : mapping
        The claim row (``claim``, ``kind``, ``values``, ``rule``, ``ours`` and ``holds`` or
        ``verdict``).

    Returns
    -------
    list of str
        The problems, each naming the claim; empty if none.
    """
    name = c.get("claim", "?")
    probs = []
    kind = c.get("kind")
    if kind not in CLAIM_KINDS:
        probs.append(f"{name!r}: kind {kind!r} is not one of {sorted(CLAIM_KINDS)}")
    rule, values = c.get("rule"), c.get("values")
    if not rule or not isinstance(values, Mapping):
        return probs + [f"{name!r}: no rule or no values"]
    target = c["verdict"] if "verdict" in c else c.get("holds")
    try:
        got = eval(rule, {"__builtins__": {}, **_SAFE}, dict(values))  # noqa: S307 - our rules
    except Exception as exc:  # noqa: BLE001 - reported
        return probs + [f"{name!r}: rule {rule!r} fails on its values: {exc!r}"]
    if isinstance(target, bool):
        got = bool(got)
    if got != target:
        probs.append(f"{name!r}: the rule {rule!r} gives {got!r} on the values {dict(values)}, "
                     f"but the row says {target!r}")
    text = str(c.get("ours", ""))
    nums = shown_numbers(text)
    shown = {}
    for k, v in values.items():
        ok, sv = _as_shown(k, v, nums, text)
        if not ok:
            probs.append(f"{name!r}: value {k} = {v!r} that the rule uses is not shown in "
                         f"{text!r}")
        shown[k] = sv
    if len(probs) == 0:
        try:
            got_shown = eval(rule, {"__builtins__": {}, **_SAFE}, shown)  # noqa: S307
        except Exception as exc:  # noqa: BLE001 - reported
            got_shown = f"error {exc!r}"
        if isinstance(target, bool) and not isinstance(got_shown, str):
            got_shown = bool(got_shown)
        if got_shown != target:
            probs.append(f"{name!r}: read as shown ({shown}), the rule {rule!r} gives "
                         f"{got_shown!r}, the row says {target!r}: show more digits")
    return probs


def check_claims(claims: Iterable[Mapping[str, Any]]) -> None:
    """Check every claim row and raise one error listing all their problems.

    Parameters
    ----------
    claims : iterable of mapping
        The claim rows.

    Raises
    ------
    ClaimError
        If any row has a problem (:func:`check_claim`).
    """
    probs = [p for c in claims for p in check_claim(c)]
    if probs:
        raise ClaimError("\n".join(probs))


def claim(text, thesis, ours, holds, note="", kind="validation", values=None, rule=None):
    """A claim row, whose verdict :func:`check_claim` can recompute from the numbers shown.

    Parameters
    ----------
    text : str
        The claim, as the thesis states it.
    thesis : str
        What the thesis shows for it (figure, table or section).
    ours : str
        What this reproduction finds, with the numbers named in ``values``.
    holds : bool
        The verdict.
    note : str
        A remark shown beside the row.
    kind : {"validation", "calibrated", "consistency"}
        The row's kind (:data:`CLAIM_KINDS`); only validation rows count in "N of M hold".
    values : dict of str to float, optional
        Name -> number as shown in ``ours``.
    rule : str, optional
        An expression over ``values`` that gives ``holds``.

    Returns
    -------
    dict
        The row: ``claim``, ``thesis``, ``ours``, ``holds``, ``note``, ``kind``, ``values``,
        ``rule``.

    Raises
    ------
    ValueError
        If ``kind`` is not one of :data:`CLAIM_KINDS`.
    """
    if kind not in CLAIM_KINDS:
        raise ValueError(f"claim kind {kind!r}; choose one of {sorted(CLAIM_KINDS)}")
    return {"claim": text, "thesis": thesis, "ours": ours, "holds": bool(holds), "note": note,
            "kind": kind, "values": dict(values or {}), "rule": rule}


def claim_counts(claims) -> dict[str, int]:
    """How many claim rows hold, counting the validation rows only.

    Parameters
    ----------
    claims : iterable of dict
        Claim rows (:func:`claim`).

    Returns
    -------
    dict of str to int
        ``hold`` and ``total`` over the validation rows, and the number of ``calibrated``
        and ``consistency`` rows (shown, never counted).
    """
    val = [c for c in claims if c.get("kind", "validation") == "validation"]
    return {"hold": sum(c["holds"] for c in val), "total": len(val),
            "calibrated": sum(c.get("kind") == "calibrated" for c in claims),
            "consistency": sum(c.get("kind") == "consistency" for c in claims)}
