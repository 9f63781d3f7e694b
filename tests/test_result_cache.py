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


def _line_figure(y):
    """A small figure of ``y`` (module level: its name is part of the cache key)."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(2, 1.5))
    ax.plot(y)
    return fig


def _written_figure(y, path):
    from wtcontrol.plotting import save_figure

    return save_figure(_line_figure(y), path).name


def test_a_figure_of_the_same_data_is_copied_not_drawn(own_cache, tmp_path,
                                                        monkeypatch) -> None:
    """The same data give the kept image, byte for byte, in another folder; other data,
    or the cache off, draw again."""
    from wtcontrol import plotting

    calls = []
    drawn = plotting.save_figure

    def counting(fig, path, dpi=110):
        calls.append(path)
        return drawn(fig, path, dpi=dpi)

    monkeypatch.setattr(plotting, "save_figure", counting)
    y = np.arange(5.0)
    first = plotting.save_cached(tmp_path / "a" / "f.png", _line_figure, y)
    again = plotting.save_cached(tmp_path / "b" / "f.png", _line_figure, y.copy())
    assert len(calls) == 1 and again.read_bytes() == first.read_bytes()
    plotting.save_cached(tmp_path / "c" / "f.png", _line_figure, y + 1)
    assert len(calls) == 2
    with results.disabled():
        plotting.save_cached(tmp_path / "d" / "f.png", _line_figure, y)
    assert len(calls) == 3
    # a function that writes its own file: the same, and its value kept with the file
    assert plotting.figure_file(_written_figure, y, tmp_path / "e" / "g.png") == "g.png"
    assert plotting.figure_file(_written_figure, y, tmp_path / "f" / "g.png") == "g.png"
    assert (tmp_path / "f" / "g.png").read_bytes() == (tmp_path / "e" / "g.png").read_bytes()
    assert len(calls) == 4
    assert results.counts()["figures"]["cached"] >= 2


def test_a_study_folder_comes_back_whole(own_cache, tmp_path) -> None:
    """cached_folder: the result and every file the study wrote (not older files), in a
    new folder, without running it."""
    ran = []

    def study(root):
        ran.append(root)
        (root / "sub").mkdir(parents=True, exist_ok=True)
        (root / "a.txt").write_text("a")
        (root / "sub" / "b.bin").write_bytes(b"\0\1")
        return {"n": 2}

    (tmp_path / "one").mkdir()
    (tmp_path / "one" / "old.txt").write_text("from an earlier run")
    k = results.key("study", 1)
    assert results.cached_folder("study", k, tmp_path / "one",
                                 lambda: study(tmp_path / "one")) == {"n": 2}
    got = results.cached_folder("study", k, tmp_path / "two", lambda: study(tmp_path / "two"))
    assert got == {"n": 2} and len(ran) == 1
    assert sorted(str(p.relative_to(tmp_path / "two")) for p in (tmp_path / "two").rglob("*")
                  if p.is_file()) == ["a.txt", "sub/b.bin"]
    assert (tmp_path / "two" / "sub" / "b.bin").read_bytes() == b"\0\1"
    with results.disabled():
        results.cached_folder("study", k, tmp_path / "three", lambda: study(tmp_path / "three"))
    assert len(ran) == 2


def test_meanwhile_runs_once_with_or_without_cases_to_run(own_cache) -> None:
    """run_many's ``meanwhile``: the caller's own work while the cases run, called once
    whether the cases run here, on workers or come from the cache."""
    calls = []
    run_many(_cases()[:1], workers=1, progress=False, cache=True,
             meanwhile=lambda: calls.append("run"))
    run_many(_cases()[:1], workers=1, progress=False, cache=True,
             meanwhile=lambda: calls.append("cached"))
    assert calls == ["run", "cached"]
