"""The aggregation study's runs begun on shared workers (wtcontrol.studies.ch6_farm.start):
the first seed, the other seeds, or all, each run once; nothing is run here (a recording
stand-in for the pool)."""

from __future__ import annotations

import pytest

from wtcontrol.runtime import results as stored
from wtcontrol.studies import ch6_farm


class _Pool:
    def __init__(self):
        self.submitted = []

    def submit(self, fn, *args):
        self.submitted.append(args)
        return ("future", args)


@pytest.fixture
def empty_results(tmp_path, monkeypatch):
    monkeypatch.setenv("WTCONTROL_RESULT_DIR", str(tmp_path / "results"))
    with stored.disabled():
        yield


def test_first_and_rest_split_every_run_once(empty_results):
    sd = ch6_farm.seeds(False)
    assert len(sd) == 3
    first, rest, every = _Pool(), _Pool(), _Pool()
    a = ch6_farm.start(first, which="first")
    b = ch6_farm.start(rest, which="rest")
    c = ch6_farm.start(every)
    assert {k[2] for k in a} == {sd[0]} and {k[2] for k in b} == set(sd[1:])
    assert sorted({**a, **b}) == sorted(c)  # together: every run of "all", once
    assert len(c) == len(sd) * len(ch6_farm.CASES)
    assert [s[:3] for s in first.submitted + rest.submitted] == [s[:3] for s in every.submitted]
    # each regulator's first seed before any second seed
    assert [s[2] for s in every.submitted[:len(ch6_farm.CASES)]] == [sd[0]] * len(ch6_farm.CASES)


def test_which_is_checked(empty_results):
    with pytest.raises(ValueError, match="which must be"):
        ch6_farm.start(_Pool(), which="second")
