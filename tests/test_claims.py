"""The claim checker: a claim whose shown numbers contradict its verdict
fails.  Hand-made rows here; every row the studies produce is checked in
tests/test_reproduce.py (Ch. 6, Ch. 7, quick mode) and tests/test_statistics.py (over seeds).
"""

from __future__ import annotations

import pytest

from wtcontrol.studies.ch6_island import claim
from wtcontrol.studies.ch6_statistics import VERDICT_RULE, verdict
from wtcontrol.studies.claims import ClaimError, check_claim, check_claims, shown_numbers

BETTER = "a_std < b_std and a_max < b_max"


def _ok():
    return claim("f-reg better than MPPT", "yes",
                 "f-reg std 95.1 mHz, max |Δf| 0.301 Hz vs MPPT std 140.2 mHz, max |Δf| 0.402 Hz",
                 True, values={"a_std": 95.1, "a_max": 0.301, "b_std": 140.2, "b_max": 0.402},
                 rule=BETTER)


def test_a_consistent_claim_passes():
    assert check_claim(_ok()) == []
    check_claims([_ok()])


def test_verdict_contradicting_the_numbers_is_caught():
    c = {**_ok(), "holds": False}
    probs = check_claim(c)
    assert len(probs) == 1 and "gives True" in probs[0] and "says False" in probs[0]
    with pytest.raises(ClaimError, match="says False"):
        check_claims([_ok(), c])


def test_the_extreme_wind_row_of_the_issue_is_caught():
    # lower std shown for all three, "does not hold" decided by the
    # unshown max |Δf|
    c = claim("extreme wind: all three regulators better than MPPT", "yes",
              "f-reg std 95 mHz; MPPT 0° 140 mHz", False,
              values={"a_std": 95.0, "a_max": 0.9, "b_std": 140.0, "b_max": 0.8}, rule=BETTER)
    probs = check_claim(c)
    assert any("a_max = 0.9" in p and "not shown" in p for p in probs)
    assert any("b_max = 0.8" in p and "not shown" in p for p in probs)


def test_a_shown_number_that_is_not_the_rules_is_caught():
    c = {**_ok(), "ours": "f-reg std 96.0 mHz, max |Δf| 0.301 Hz vs MPPT std 140.2 mHz, "
         "max |Δf| 0.402 Hz"}  # 96.0 shown, 95.1 used
    assert any("a_std = 95.1" in p for p in check_claim(c))


def test_too_few_digits_to_read_the_verdict_is_caught():
    c = claim("P-reg dips less than f-reg", "yes", "nadir P-reg 49.82 vs f-reg 49.82 Hz", True,
              values={"p": 49.8241, "f": 49.8236}, rule="p > f")
    probs = check_claim(c)
    assert len(probs) == 1 and "show more digits" in probs[0]
    c["ours"] = "nadir P-reg 49.8241 vs f-reg 49.8236 Hz"
    assert check_claim(c) == []


def test_a_row_without_rule_or_kind_is_caught():
    c = {**_ok(), "rule": None}
    assert any("no rule" in p for p in check_claim(c))
    c = {**_ok(), "kind": "result"}
    assert any("kind 'result'" in p for p in check_claim(c))
    c = {**_ok(), "rule": "a_std < c_std"}
    assert any("fails on its values" in p for p in check_claim(c))


def test_words_and_missing_values():
    c = claim("ride-through", "yes", "run ok, ends at n/a s", False,
              values={"status": "ok", "t": None}, rule="status == 'ok' and t is not None")
    assert check_claim(c) == []
    c = {**c, "ours": "run stall"}
    probs = check_claim(c)
    assert any("status = 'ok'" in p for p in probs) and any("t = None" in p for p in probs)


def test_rows_over_seeds_use_the_verdict_rule():
    for k, n in ((45, 50), (44, 50), (5, 50), (6, 50), (25, 50), (4, 4), (0, 4)):
        row = {"claim": "x", "kind": "validation", "ours": f"{k}/{n}", "values": {"k": k, "n": n},
               "rule": VERDICT_RULE, "verdict": verdict(k, n)[0], "holds": k}
        assert check_claim(row) == [], (k, n)
        for other in ("holds with confidence", "does not hold", "depends on the series"):
            if other != row["verdict"]:
                assert check_claim({**row, "verdict": other}), (k, n, other)


def test_shown_numbers():
    assert shown_numbers("std 95.1 mHz, −1.50 pp, +0.2, 3/4 seeds, 6.0°, 1e-3") == [
        (95.1, 1), (-1.5, 2), (0.2, 1), (3.0, 0), (4.0, 0), (6.0, 1), (1e-3, 0)]
