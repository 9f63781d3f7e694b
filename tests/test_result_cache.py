"""The user cache of finished case results (wtcontrol.runtime.results, wtcontrol.runs.stored):
a case this code ran before gives the same result from the cache, a code change (another
source fingerprint) or ``fresh`` computes it again."""

from __future__ import annotations

import json
import uuid

import numpy as np
import pytest

from wtcontrol.runs.scenario import Scenario, run_many
from wtcontrol.runtime import cache, results


@pytest.fixture
def own_cache(monkeypatch):
    """A folder of the user cache of its own (the compiled kernels stay shared)."""
    kind = f"cases-test-{uuid.uuid4().hex[:8]}"
    monkeypatch.setattr(results, "KIND_DIR", kind)
    yield kind
    import shutil

    shutil.rmtree(results.folder(), ignore_errors=True)


def _cases():
    # two short turbine runs (different winds): the cache must keep them apart
    return [Scenario(name=f"t{i}", system="turbine", wind={"kind": "normal", "seed": i + 1},
                     duration=20.0) for i in range(2)]


def _delta(before):
    now = results.counts().get("scenario", {"cached": 0, "computed": 0})
    was = before.get("scenario", {"cached": 0, "computed": 0})
    return {k: now[k] - was[k] for k in now}


def test_second_run_comes_from_the_cache_and_equals_the_first(own_cache) -> None:
    before = results.counts()
    first = run_many(_cases(), workers=1, traces=True, progress=False, cache=True)
    assert _delta(before) == {"cached": 0, "computed": 2}
    before = results.counts()
    again = run_many(_cases(), workers=1, traces=True, progress=False, cache=True)
    assert _delta(before) == {"cached": 2, "computed": 0}
    for a, b in zip(first, again, strict=True):
        np.testing.assert_equal(a["metrics"], b["metrics"])  # NaN equal to NaN
        assert a["events"] == b["events"]
        np.testing.assert_array_equal(a["result"]["omega"], b["result"]["omega"])
        np.testing.assert_array_equal(a["result"].t, b["result"].t)
    # the two winds gave two results (a key that ignored the wind would return one twice)
    assert first[0]["metrics"] != first[1]["metrics"]
    # another input (the duration) is another case
    before = results.counts()
    longer = [Scenario(name="t0", system="turbine", wind={"kind": "normal", "seed": 1},
                       duration=21.0)]
    run_many(longer, workers=1, progress=False, cache=True)
    assert _delta(before) == {"cached": 0, "computed": 1}


def test_a_code_change_or_fresh_computes_again(own_cache, monkeypatch) -> None:
    cases = _cases()[:1]
    run_many(cases, workers=1, progress=False, cache=True)
    before = results.counts()
    with results.disabled():  # wtcontrol reproduce --fresh
        run_many(cases, workers=1, progress=False, cache=True)
    assert _delta(before) == {"cached": 0, "computed": 1}
    # another source fingerprint: another cache folder, nothing found there
    monkeypatch.setattr(cache, "fingerprint", lambda: "0123456789abcdef")
    before = results.counts()
    run_many(cases, workers=1, progress=False, cache=True)
    assert _delta(before) == {"cached": 0, "computed": 1}
    where = results.folder()
    assert where.parent.name == "v1-0123456789abcdef" and where.name == own_cache
    assert (where / "scenario").is_dir()
    import shutil

    shutil.rmtree(where.parent, ignore_errors=True)


def test_without_cache_nothing_is_kept(own_cache, monkeypatch) -> None:
    monkeypatch.setenv("WTCONTROL_RESULT_CACHE", "0")
    run_many(_cases()[:1], workers=1, progress=False, cache=True)
    monkeypatch.delenv("WTCONTROL_RESULT_CACHE")
    before = results.counts()
    run_many(_cases()[:1], workers=1, progress=False, cache=True)
    assert _delta(before) == {"cached": 0, "computed": 1}


def test_user_files_are_never_cached(own_cache, tmp_path) -> None:
    assert results.cacheable_paths(None, "normal", {"kind": "normal", "seed": 3})
    assert not results.cacheable_paths("my/turbine.toml")
    assert not results.cacheable_paths({"file": "w.csv", "represents": "farm"})
    assert not results.cacheable_paths(tmp_path / "wind.csv")


def test_a_broken_entry_is_computed_again(own_cache) -> None:
    k = results.key("x", 1)
    results.store("t", k, {"a": 1})
    assert results.load("t", k) == {"a": 1}
    (results.folder() / "t" / f"{k}.pkl").write_bytes(b"not a pickle")
    assert results.load("t", k) is results.MISSING
    assert not list((results.folder() / "t").glob(".*.tmp"))  # no partial file


def test_sweep_cases_reused_in_another_folder(own_cache, tmp_path) -> None:
    """A sweep's finished cases go into a new output folder from the cache: the sweep
    skips them and its table is the same."""
    from wtcontrol.runs.stored import reused_cases
    from wtcontrol.runs.sweep import run_sweep, sweep_from_mapping

    spec = sweep_from_mapping({"name": "tiny", "base": {"system": "turbine",
                                                        "duration": 20.0},
                               "factors": {"beta0": [-1.0, 2.0]}})
    ids = [c.id for c in spec.cases]
    with reused_cases(tmp_path / "a", ids, "tiny") as got:
        first = run_sweep(spec, tmp_path / "a", workers=1, progress=False)
    assert got["cached"] == 0 and first.attrs["ran"] == 2
    with reused_cases(tmp_path / "b", ids, "tiny") as got:
        again = run_sweep(spec, tmp_path / "b", workers=1, progress=False)
    assert got["cached"] == 2 and again.attrs["ran"] == 0
    cols = [c for c in first.columns if c not in ("wall_s", "cpu_s", "host", "pid")]
    assert first[cols].equals(again[cols])
    rec = json.loads((tmp_path / "b" / "cases" / f"{ids[0]}.json").read_text())
    assert rec["provenance"]["fingerprint"] == cache.fingerprint()


def test_results_kept_where_the_setting_says(own_cache, tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("WTCONTROL_RESULT_DIR", str(tmp_path / "results"))
    where = results.folder()
    assert where == tmp_path / "results" / f"v1-{cache.fingerprint()}" / own_cache
    run_many(_cases()[:1], workers=1, progress=False, cache=True)
    assert len(list((where / "scenario").glob("*.pkl"))) == 1
    (tmp_path / "file").write_text("")
    from wtcontrol.runtime.settings import SettingsError

    with monkeypatch.context() as mp:
        mp.setenv("WTCONTROL_RESULT_DIR", str(tmp_path / "file"))
        with pytest.raises(SettingsError, match="WTCONTROL_RESULT_DIR"):
            results.folder()
