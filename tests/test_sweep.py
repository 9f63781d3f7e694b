"""Sweeps: the sweep file, local and Dask runs, resuming."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pandas as pd
import pytest

from wtcontrol.cli import main as cli
from wtcontrol.core.params import ParameterError
from wtcontrol.models.wind.farm_scale import DEFAULT_MODEL
from wtcontrol.runs import sweep as sweep_mod
from wtcontrol.runs.sweep import load_sweep, run_sweep, sweep_from_mapping
from wtcontrol.runtime.cache import fingerprint

SWEEP = """
name = "tiny"
[base]
duration = 30.0
regulator = "f-reg"
[base.wind]
kind = "normal"
[factors]
seed = { start = 0, stop = 2 }
beta0 = [-1.0, 3.3]
"""

METRICS = ["energy_MWh", "nadir_Hz", "f_std_Hz", "time_outside_49_9_50_1_s"]


def records(out):
    """The case records of a sweep's output folder, by case id."""
    return sweep_mod._read_records(out)


def batch_files(out):
    return sorted((out / "cases").glob("batch-*.json"))


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


# ------------------------------------------------------------------------------------------
# The sweep file
# ------------------------------------------------------------------------------------------
def test_factors_product_and_ids(tmp_path):
    spec = load_sweep(write(tmp_path, SWEEP + 'reg_k_fs = [5.0, 10.0]\nwind_share = ["36%"]\n'))
    assert len(spec) == 2 * 2 * 2 and spec.name == "tiny"
    assert spec.factor_names == ("seed", "beta0", "reg_k_fs", "case")
    c = spec.cases[0]
    assert c.factors == {"system": "island", "regulator": "f-reg", "case": "36%",
                         "beta0": -1.0, "duration": 30.0, "pitch_regulated": True,
                         "kind": "normal", "seed": 0, "reg_k_fs": 5.0,
                         "model": DEFAULT_MODEL}  # the wind model resolved into the case
    assert c.scenario.wind == {"kind": "normal", "seed": 0, "model": DEFAULT_MODEL}
    assert c.scenario.params == {"reg_k_fs": 5.0} and c.scenario.case == "36%"
    # ids depend on the settings only: the same case in another file has the same id
    again = sweep_from_mapping({"base": {"duration": 30, "regulator": "f-reg",
                                         "case": "36%"},
                                "factors": {"reg_k_fs": 5.0, "seed": [0], "beta0": -1}})
    assert again.cases[0].id == c.id
    assert len({x.id for x in spec.cases}) == len(spec)


def test_groups_are_united_without_duplicates():
    spec = sweep_from_mapping({"base": {"duration": 30.0},
                               "factors": [{"regulator": ["mppt", "f-reg"], "seed": [1]},
                                           {"regulator": ["f-reg"], "seed": [1, 2],
                                            "reg_k_fp": [100.0]},
                                           {"regulator": "f-reg", "seed": 1}]})
    regs = [(c.factors["regulator"], c.factors["seed"], c.factors.get("reg_k_fp"))
            for c in spec.cases]
    assert regs == [("mppt", 1, None), ("f-reg", 1, None), ("f-reg", 1, 100.0),
                    ("f-reg", 2, 100.0)]


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ('nme = "x"\n', r"s\.toml: unknown key\(s\) \['nme'\]"),
        ("[factors]\nbeta = [1.0]\n", r"s\.toml \[factors\]: beta = 1.0: a parameter value.*"
                                      r"|not a parameter"),
        ("[factors]\nbeta0 = [3.3, 99]\n", r"s\.toml \[factors\]: beta0 = 99: a pitch offset"),
        ('[factors]\nregulator = ["q-reg"]\n', r"regulator = 'q-reg': allowed"),
        ('[factors]\nwind_share = ["50%"]\n', r"wind_share = '50%': allowed '22%'"),
        ("[factors]\nseed = {start = 3, stop = 3}\n", r"seed: empty range"),
        ("[factors]\nseed = {begin = 0, stop = 3}\n", r"seed: a range is.*'begin'"),
        ("[factors]\nseed = [-1]\n", r"seed = -1: a non-negative integer"),
        ('[factors]\nkind = ["gusty"]\n', r"kind = 'gusty'"),
        ("[factors]\ni_ref = [0.0]\n", r"i_ref = 0.0: a turbulence intensity"),
        ("[factors]\nti = [0.7]\n", r"ti = 0.7: a turbulence intensity TI"),
        ('[factors]\nturb_class = ["D"]\n', r"turb_class = 'D': allowed \['A', 'A\+', 'B', 'C'\]"),
        ('[factors]\npercentile = ["50%"]\n', r"percentile = '50%': allowed"),
        ('[factors]\nmethod = ["magic"]\n',
         r"method = 'magic': allowed \['coherent', 'filter', 'direct'\]"),
        ('[base]\nregulator = "f-reg"\n[factors]\nreg_k_fs = [-1.0]\n',
         r"reg_k_fs = -1.0 pu/pu is out of range \[0.0, 1000.0\]"),
        ('[base]\nregulator = "f-reg"\n[factors]\nreg_kfs = [1.0]\n',
         r"reg_kfs: not a parameter of the island with regulator 'f-reg'"),
        ("[factors]\nreg_k_fs = [1.0]\n", r"reg_k_fs: not a parameter .* regulator 'mppt'"),
        ("[factors]\nv_ave = [10.0]\n", r"v_ave and c belong to the extreme"),
        ('[base.wind]\nreference = "normal"\n[factors]\nseed = [1]\n',
         r"a wind factor needs a synthetic wind"),
        ("[base]\ndurtion = 5\n", r"\[base\]: unknown key\(s\) \['durtion'\]"),
        ("[base.wind]\nband = true\n", r"band = True: false"),
    ],
)
def test_bad_sweep_files(tmp_path, text, match):
    with pytest.raises(ParameterError, match=match):
        load_sweep(write(tmp_path, text))


# ------------------------------------------------------------------------------------------
# Running, resuming
# ------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep")
    spec_file = write(d, SWEEP)
    out = d / "out"
    frame = run_sweep(spec_file, out, workers=2, progress=False)
    return spec_file, out, frame


def test_local_sweep_writes_cases_and_table(local_run):
    spec_file, out, frame = local_run
    spec = load_sweep(spec_file)
    assert frame.attrs["ran"] == 4 and frame.attrs["skipped"] == 0
    assert list(frame.index) == [c.id for c in spec.cases]
    assert (frame["status"] == "ok").all()
    for col in ("seed", "beta0_deg", "duration_s", "regulator", "kind", *METRICS,
                "wind_mean_ms", "message", "energy_yield"):
        assert col in frame.columns, col
    assert frame.attrs["factor_columns"]["beta0"] == "beta0_deg"
    # deloading costs energy on every seed (Sec. 6.3)
    e = frame.pivot_table(index="seed", columns="beta0_deg", values="energy_MWh")
    assert (e[3.3] < e[-1.0]).all()
    # the files: one per batch holding its cases' records, the tidy table as Parquet and
    # CSV, nothing half-written
    files = batch_files(out)
    assert files and sorted(files) == sorted((out / "cases").glob("*.json"))
    in_files = [r["case_id"] for f in files for r in json.loads(f.read_text())["records"]]
    assert sorted(in_files) == sorted(c.id for c in spec.cases)  # each case once
    rec = records(out)[spec.cases[0].id]
    assert {"case_id", "factors", "status", "metrics", "wind", "provenance"} <= set(rec)
    # the scenario is not stored: the factors give it (the case id is their hash)
    assert "scenario" not in rec and rec["factors"] == spec.cases[0].factors
    assert rec["provenance"]["fingerprint"] == fingerprint()
    pq = pd.read_parquet(out / "results.parquet")
    csv = pd.read_csv(out / "results.csv", index_col="case_id")
    np.testing.assert_allclose(pq["energy_MWh"], frame["energy_MWh"])
    np.testing.assert_allclose(csv["nadir_Hz"], frame["nadir_Hz"])
    assert not list(out.rglob(".*.tmp"))


def test_resume_after_deleting_results(local_run):
    spec_file, out, frame = local_run
    gone = batch_files(out)[:1]
    n_gone = sum(len(json.loads(f.read_text())["records"]) for f in gone)
    for f in gone:
        f.unlink()
    again = run_sweep(spec_file, out, workers=2, progress=False)
    assert 1 <= n_gone < 4
    assert again.attrs["ran"] == n_gone and again.attrs["skipped"] == 4 - n_gone
    pd.testing.assert_frame_equal(again[METRICS], frame[METRICS])  # deterministic


def test_resume_recomputes_cases_of_other_code(tmp_path, capsys):
    """A case file written by wtcontrol code with another source fingerprint is recomputed
    on resume (and counted), unless the user keeps it."""
    spec_file = write(tmp_path, SWEEP.replace("stop = 2", "stop = 1"))
    out = tmp_path / "out"
    first = run_sweep(spec_file, out, workers=1, progress=False)
    assert first.attrs["ran"] == 2 and first.attrs["stale"] == 0
    victim = batch_files(out)[0]
    batch = json.loads(victim.read_text())
    rec = batch["records"][0]
    rec["provenance"]["fingerprint"] = "0123456789abcdef"  # "an older wtcontrol"
    rec["metrics"]["nadir_Hz"] = -1.0  # a result the current code would not give
    victim.write_text(json.dumps(batch))
    kept = run_sweep(spec_file, out, workers=1, progress=False, keep_stale=True)
    assert kept.attrs["ran"] == 0 and kept.attrs["stale"] == 1
    assert (kept["nadir_Hz"] == -1.0).sum() == 1
    assert "1 finished case(s) were computed by other wtcontrol code" in capsys.readouterr().err
    again = run_sweep(spec_file, out, workers=1, progress=False)
    assert again.attrs["ran"] == 1 and again.attrs["skipped"] == 1 and again.attrs["stale"] == 1
    pd.testing.assert_frame_equal(again[METRICS], first[METRICS])
    assert records(out)[rec["case_id"]]["provenance"]["fingerprint"] == fingerprint()
    assert json.loads((out / "sweep.json").read_text())["stale"] == 1


def _interrupt_after(n, seen):
    """An ``on_result`` hook that records each case id and interrupts the sweep at the n-th."""
    def hook(rec):
        seen.append(rec["case_id"])
        if len(seen) == n:
            raise KeyboardInterrupt
    return hook


def test_resume_after_an_interrupted_run(tmp_path):
    spec_file = write(tmp_path, SWEEP.replace("stop = 2", "stop = 3"))
    out = tmp_path / "out"
    seen = []
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec_file, out, workers=1, progress=False, on_result=_interrupt_after(2, seen))
    # the hook runs after its batch's file is written: whole batches on disk, the seen
    # cases among them
    saved = records(out)
    assert set(seen) <= set(saved) and 2 <= len(saved) < 6
    assert not list(out.rglob(".*.tmp"))
    frame = run_sweep(spec_file, out, workers=2, progress=False)
    assert frame.attrs["ran"] == 6 - len(saved) and frame.attrs["skipped"] == len(saved)
    assert (frame["status"] == "ok").all() and len(frame) == 6


def test_a_case_recorded_twice_takes_the_newer_file(tmp_path):
    """A case with a finished record in its batch file and an ``error`` record in a
    single-case file: the newer of the two files decides whether a resume runs it again."""
    spec_file = write(tmp_path, SWEEP)
    out = tmp_path / "out"
    first = run_sweep(spec_file, out, workers=1, progress=False)
    n = len(first)
    cid = first.index[0]
    batch = next(f for f in batch_files(out) if cid in f.read_text())
    failed = {**records(out)[cid], "status": sweep_mod.ERROR}
    single = out / "cases" / f"{cid}.json"
    single.write_text(json.dumps(failed))
    t_batch = batch.stat().st_mtime
    os.utime(single, (t_batch - 100.0, t_batch - 100.0))  # the error is older: done
    again = run_sweep(spec_file, out, workers=1, progress=False)
    assert again.attrs["ran"] == 0 and again.attrs["skipped"] == n
    os.utime(single, (t_batch + 100.0, t_batch + 100.0))  # the error is newer: run again
    again = run_sweep(spec_file, out, workers=1, progress=False)
    assert again.attrs["ran"] == 1 and again.attrs["skipped"] == n - 1


def test_batch_files_resume_with_the_same_records(tmp_path, monkeypatch):
    """An interrupted sweep keeps whole batches (one atomic file each, no temporary file
    left), a damaged batch file's cases and a deleted batch's run again, a single-case
    file of the earlier layout is read, and the records after resuming are those of one
    uninterrupted run: every metric, status, event and wind statistic."""
    spec_file = write(tmp_path, SWEEP.replace("stop = 2", "stop = 3"))
    whole = run_sweep(spec_file, tmp_path / "whole", workers=1, progress=False)
    out = tmp_path / "cut"
    seen = []
    by_two = sweep_mod._batches  # the two cases of each seed's wind in one batch
    monkeypatch.setattr(sweep_mod, "_batches",
                        lambda jobs, slots, size=None: by_two(jobs, slots, 2))
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec_file, out, workers=1, progress=False,
                  on_result=_interrupt_after(3, seen))
    files = batch_files(out)
    assert not list(out.rglob(".*.tmp"))
    assert [len(json.loads(f.read_text())["records"]) for f in files] == [2, 2]
    # a file damaged (not by this code: its writes are atomic) and one in the
    # single-case layout
    first, second = (json.loads(f.read_text())["records"] for f in files)
    files[0].write_text(files[0].read_text()[:40])
    files[1].unlink()
    (out / "cases" / f"{second[0]['case_id']}.json").write_text(json.dumps(second[0]))
    frame = run_sweep(spec_file, out, workers=1, progress=False)
    assert frame.attrs["ran"] == 5 and frame.attrs["skipped"] == 1
    a, b = records(tmp_path / "whole"), records(out)
    assert sorted(a) == sorted(b) == sorted(whole.index)
    keys = ("status", "events", "metrics", "wind", "t_end_s", "factors")
    for cid in a:
        assert {k: a[cid][k] for k in keys} == {k: b[cid][k] for k in keys}, cid
    cols = [c for c in whole.columns if c not in ("wall_s",)]
    pd.testing.assert_frame_equal(frame[cols], whole[cols], check_exact=True)


def test_rejected_wind_is_a_finished_case(tmp_path):
    # a series that leaves its band (here a narrow one: 6-9 m/s) is not clipped but
    # recorded as rejected (the normal band 4-12 m/s keeps it below rated, Sec. 6.4.1)
    spec = {"name": "band", "base": {"duration": 20.0, "wind": {"band": [6.0, 9.0]}},
            "factors": {"v_mean": [8.0, 10.0], "seed": [0]}}
    frame = run_sweep(spec, tmp_path, workers=1, progress=False)
    assert list(frame["status"]) == ["ok", "wind rejected"]
    assert np.isnan(frame["energy_MWh"].iloc[1])
    again = run_sweep(spec, tmp_path, workers=1, progress=False)
    assert again.attrs["ran"] == 0


def test_dask_local_cluster_runs_the_same_cases(local_run, tmp_path):
    distributed = pytest.importorskip("distributed")
    spec_file, _, frame = local_run
    # no dashboard; the scheduler's HTTP server (always started) on a free port, not on
    # 8787, which another cluster on this host may hold
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=None,
                                  scheduler_kwargs={"dashboard_address": ":0"}) as cluster:
        out = tmp_path / "dask"
        dframe = run_sweep(spec_file, out, scheduler=cluster.scheduler_address,
                           progress=False)
        assert dframe.attrs["ran"] == 4
        assert {r["pid"] for r in records(out).values()}
        # resume on the cluster: only the deleted batch's cases run again
        gone = batch_files(out)[0]
        n_gone = len(json.loads(gone.read_text())["records"])
        gone.unlink()
        with distributed.Client(cluster) as client:
            again = run_sweep(spec_file, out, scheduler=client, progress=False)
    assert again.attrs["ran"] == n_gone
    pd.testing.assert_frame_equal(dframe[METRICS], frame[METRICS])
    pd.testing.assert_frame_equal(again[METRICS], frame[METRICS])


def test_cli(tmp_path, capsys):
    spec_file = write(tmp_path, SWEEP.replace("stop = 2", "stop = 1"))
    out = tmp_path / "out"
    assert cli(["sweep", str(spec_file), "--out", str(out), "--no-progress",
                "--workers", "1"]) == 0
    assert "2 cases (2 run now, 0 finished before)" in capsys.readouterr().out
    assert cli(["sweep", str(spec_file), "--out", str(out), "--list"]) == 0
    assert capsys.readouterr().out.count("  done  ") == 2
    bad = write(tmp_path, "[factors]\nbeta0 = [99]\n", "bad.toml")
    assert cli(["sweep", str(bad), "--out", str(out)]) == 2
    assert "bad.toml [factors]: beta0 = 99" in capsys.readouterr().err


def test_a_case_that_raises_is_recorded_and_retried(tmp_path, monkeypatch):
    import wtcontrol.runs.scenario as scenario

    real = scenario.run_scenario

    def flaky(sc, **kw):
        if sc.beta0 == 3.3:
            raise RuntimeError("boom")
        return real(sc, **kw)

    monkeypatch.setattr(scenario, "run_scenario", flaky)
    spec = {"base": {"duration": 10.0}, "factors": {"beta0": [-1.0, 3.3]}}
    frame = run_sweep(spec, tmp_path, workers=1, progress=False)
    assert list(frame["status"]) == ["ok", "error"] and len(frame.attrs["errors"]) == 1
    rec = records(tmp_path)[frame.index[1]]
    assert "RuntimeError: boom" in rec["message"]
    monkeypatch.setattr(scenario, "run_scenario", real)
    again = run_sweep(spec, tmp_path, workers=1, progress=False)
    assert again.attrs["ran"] == 1 and (again["status"] == "ok").all()


# ------------------------------------------------------------------------------------------
# The table: units, messages, energy yield; batches
# ------------------------------------------------------------------------------------------
def test_factor_columns_carry_their_units():
    from wtcontrol.runs.sweep import factor_column

    assert [factor_column(k) for k in ("beta0", "duration", "v_mean", "seed", "kind",
                                       "ti", "regulator", "reg_k_fs", "pitch_kp")] == [
        "beta0_deg", "duration_s", "v_mean_ms", "seed", "kind", "ti", "regulator",
        "reg_k_fs_pu_per_pu", f"pitch_kp_{_suffix('pitch_kp')}"]


def _suffix(name):
    from wtcontrol.runs.sweep import _param_range, _unit_suffix

    return _unit_suffix(_param_range(name)[2])


def test_energy_yield_against_mppt_on_the_same_wind(tmp_path):
    """energy_yield = energy / energy of MPPT at 0° on the same seed (Sec. 6.3): 1 for the
    reference itself, below 1 for a deloaded case; NaN where the sweep lacks the reference
    (here the f-reg case of seed 1, whose MPPT run is not in the sweep)."""
    spec = {"base": {"duration": 30.0},
            "factors": [{"regulator": ["mppt", "f-reg"], "beta0": [-1.0, 3.3], "seed": [0]},
                        {"regulator": "f-reg", "beta0": 3.3, "seed": 1}]}
    frame = run_sweep(spec, tmp_path, workers=1, progress=False)
    assert (frame["status"] == "ok").all() and len(frame) == 5
    ref = frame[(frame["regulator"] == "mppt") & (frame["beta0_deg"] == -1.0)]
    assert len(ref) == 1
    s0 = frame[frame["seed"] == 0]
    np.testing.assert_allclose(s0["energy_yield"],
                               s0["energy_MWh"] / ref["energy_MWh"].iloc[0], rtol=1e-12)
    assert (s0["energy_reference"] == ref.index[0]).all()
    assert ref["energy_yield"].iloc[0] == 1.0
    deloaded = s0[s0["beta0_deg"] == 3.3]
    assert (deloaded["energy_yield"] < 1.0).all() and (deloaded["energy_yield"] > 0.5).all()
    lone = frame[frame["seed"] == 1]
    assert lone["energy_yield"].isna().all() and (lone["energy_reference"] == "").all()
    pq = pd.read_parquet(tmp_path / "results.parquet")
    np.testing.assert_allclose(pq["energy_yield"], frame["energy_yield"])


def test_reference_ids_memoised_are_the_ids_computed_alone():
    """The table finds each case's energy reference once per distinct reference
    (results_table's memo): every id it gives is the id computed for that case alone, also
    where two references differ only by a value's type (1, 1.0 and True are equal Python
    keys but not the same JSON, so not the same case id)."""
    from wtcontrol.runs.sweep import Case, _reference_id

    spec = sweep_from_mapping({"base": {"duration": 30.0},
                               "factors": [{"regulator": ["mppt", "f-reg", "c-reg"],
                                            "beta0": [-1.0, 3.3], "seed": [0, 1, 2],
                                            "case": ["22%", "36%"]}]})
    memo: dict = {}
    got = [_reference_id(c, memo) for c in spec.cases]
    assert got == [_reference_id(c) for c in spec.cases]
    assert len(memo) == 6  # three seeds x two islands
    values = [1, 1.0, True, [1], [1.0]]
    typed = [Case(f"s{i}", {"system": "island", "seed": v}, None)
             for i, v in enumerate(values)]
    typed += [Case(f"w{i}", {"system": "island", "wind": {"kind": "normal", "band": v}}, None)
              for i, v in enumerate(values)]
    memo = {}
    ids = [_reference_id(c, memo) for c in typed]
    assert ids == [_reference_id(c) for c in typed] and len(set(ids)) == 10


def test_case_ids_put_together_per_group_are_the_ids_encoded_whole():
    """sweep_from_mapping encodes the entries shared by a group's cases once
    (runs.sweep._GroupIds); every id is still the hash of the whole settings' JSON
    (_case_id), also for the values equal in Python but not in JSON (1, 1.0, True; 0.0 and
    -0.0) and for the wind model derived from a varying method."""
    from wtcontrol.runs.sweep import _case_id, _GroupIds

    spec = sweep_from_mapping({"base": {"duration": 30.0, "regulator": "f-reg"},
                               "factors": [{"beta0": [0.0, -0.0, 3.3], "seed": [0, 1],
                                            "reg_k_fs": 5.0, "case": ["22%", "36%"]},
                                           {"method": ["coherent", "filter"], "seed": 2,
                                            "beta0": -1.0}]})
    assert len(spec) == 3 * 2 * 2 + 2
    assert [c.id for c in spec.cases] == [_case_id(c.factors) for c in spec.cases]
    assert len({c.factors["model"] for c in spec.cases[-2:]}) == 2
    values = [1, 1.0, True, 0.0, -0.0, None, "x", "\u00e9", [1, 2], {"a": 1.5}, 1, 0.0]
    ids = _GroupIds({"v"})
    got = [ids({"a": 2.0, "v": v, "z": "same"}) for v in values]
    assert got == [_case_id({"a": 2.0, "v": v, "z": "same"}) for v in values]
    assert len(set(got)) == len(values) - 2  # the two repeated values only


def test_a_group_checks_its_parameters_against_every_system_it_makes():
    """A group's parameter keys are checked once per system (not once per group): a gain
    of the f-reg refused where the same group also makes MPPT cases."""
    with pytest.raises(ParameterError, match=r"reg_k_fs: not a parameter .* regulator 'mppt'"):
        sweep_from_mapping({"base": {"duration": 30.0},
                            "factors": {"regulator": ["f-reg", "mppt"], "reg_k_fs": 5.0}})


def test_warm_workers_hand_each_worker_one_case_of_every_system():
    """Before a large sweep each worker gets one case of each system (the systems built and
    their kernels loaded while the sweep's cases are made), every other worker in reverse
    order (on a cold cache they compile different systems first)."""
    from wtcontrol.runs.sweep import _system_key, _warm, warm_workers

    spec = sweep_from_mapping({"base": {"duration": 10.0},
                               "factors": [{"regulator": ["mppt", "f-reg"], "seed": [0, 1],
                                            "case": ["22%", "36%"]}]})

    class Pool:
        def __init__(self):
            self.calls = []

        def submit(self, fn, batch):
            self.calls.append((fn, batch))
            return len(batch)

    pool = Pool()
    assert warm_workers(spec, pool, 3) == [4, 4, 4]
    batches = [b for _, b in pool.calls]
    assert all(fn is _warm for fn, _ in pool.calls)
    keys = [[_system_key(c) for c in b] for b in batches]
    assert len(set(keys[0])) == 4 and keys[1] == keys[0][::-1] and keys[2] == keys[0]
    assert _warm(batches[0][:1]) == 1  # runs in this process: the case's system built


def test_the_table_says_why_a_case_is_not_ok(tmp_path, monkeypatch):
    spec = {"name": "band", "base": {"duration": 20.0, "wind": {"band": [6.0, 9.0]}},
            "factors": {"v_mean": [8.0, 10.0], "seed": [0]}}
    frame = run_sweep(spec, tmp_path / "band", workers=1, progress=False)
    assert "v_mean_ms" in frame.columns
    assert list(frame["message"].str.split(":").str[0]) == ["", "wind rejected"]
    rec = records(tmp_path / "band")[frame.index[1]]
    assert frame["message"].iloc[1] == f"wind rejected: {rec['message']}"
    csv = pd.read_csv(tmp_path / "band" / "results.csv", index_col="case_id",
                      keep_default_na=False)
    assert csv["message"].iloc[1].startswith("wind rejected: ")

    import wtcontrol.runs.scenario as scenario

    def boom(sc, **kw):
        raise RuntimeError("boom")

    monkeypatch.setattr(scenario, "run_scenario", boom)
    frame = run_sweep({"base": {"duration": 10.0}}, tmp_path / "err", workers=1,
                      progress=False)
    assert list(frame["message"]) == ["error: RuntimeError: boom"]


def test_batches_keep_one_wind_together():
    from wtcontrol.runs.sweep import _batches, _group_key, _system_key

    spec = sweep_from_mapping({"base": {"duration": 10.0},
                               "factors": {"seed": {"stop": 7},
                                           "regulator": ["mppt", "f-reg", "p-reg"]}})
    jobs = [c.to_dict() for c in spec.cases]
    batches = _batches(jobs, slots=2, size=2)
    assert sorted(j["id"] for b in batches for j in b) == sorted(j["id"] for j in jobs)
    # one wind (seed) a batch, its systems in order within it: 7 seeds x 3 regulators in
    # batches of at most 2 -> 2 batches per seed
    assert all(len(b) <= 2 and len({_group_key(j) for j in b}) == 1 for b in batches)
    assert len(batches) == 14
    flat = [j for b in batches for j in b]
    assert [_system_key(j) for j in flat[:3]] == sorted(_system_key(j) for j in flat[:3])
    # every other batch backwards: two workers' first batches (one seed's three systems
    # each) start with different systems, so that on a cold cache they compile different
    # ones first
    whole = _batches(jobs, slots=2, size=3)
    first = [[_system_key(j) for j in b] for b in whole[:2]]
    assert first[0] == sorted(first[0]) and first[1] == sorted(first[1])[::-1]
    assert first[0][0] != first[1][0] and len(set(first[0])) == 3
    # default sizes: guided -- at most BATCH_MAX, at most 1/BATCH_SHARE of a worker's
    # share of the cases left, whole winds while they fit
    from wtcontrol.runs.sweep import BATCH_MAX, BATCH_SHARE

    many = [c.to_dict() for c in sweep_from_mapping(
        {"base": {"duration": 10.0}, "factors": {"seed": {"stop": 700},
                                                 "regulator": ["mppt", "f-reg", "p-reg"]}}
    ).cases]  # 2100 cases, 700 winds of 3
    sizes, where = [], {}
    left = len(many)
    for n, b in enumerate(_batches(many, slots=2)):
        assert len(b) <= min(BATCH_MAX, math.ceil(left / (BATCH_SHARE * 2)))
        for j in b:
            where.setdefault(_group_key(j), set()).add(n)
        sizes.append(len(b))
        left -= len(b)
    assert left == 0 and sizes[0] == 63 and sizes[-1] == 1  # 21 whole winds; one case
    # a wind is split only where the batches are smaller than it (at the end)
    assert sum(len(v) > 1 for v in where.values()) <= sum(s < 3 for s in sizes)
    assert len(sizes) < len(many) / 40  # ~50 round trips, not 2100
    assert max(sizes[-len(sizes) // 4:]) < BATCH_MAX // 2  # small at the end


def test_a_worker_reuses_its_systems_and_winds_with_the_same_results(monkeypatch):
    """The cases of one process share its assemblies and the wind of their seed (made
    once, not once a case) and give the same records, bit for bit, as cases run alone."""
    import wtcontrol.runs.scenario as scenario
    import wtcontrol.runs.sweep as sweep

    spec = sweep_from_mapping({"base": {"duration": 30.0},
                               "factors": {"seed": [0, 1],
                                           "regulator": ["mppt", "f-reg"]}})
    jobs = [c.to_dict() for c in spec.cases]
    alone = []
    for j in jobs:
        sweep._WINDS.clear()
        alone.append(sweep.run_case(j))
    made = []
    real = scenario.wind_for
    def counted(sc):  # a synthesis (run_scenario passes the series made on)
        if isinstance(sc.wind, dict):
            made.append(sc.wind)
        return real(sc)

    monkeypatch.setattr(scenario, "wind_for", counted)
    sweep._WINDS.clear()
    together = [r for b in sweep._batches(jobs, 1) for r in sweep.run_cases(b)]
    assert len(made) == 2  # one wind per seed, 4 cases
    by_id = {r["case_id"]: r for r in together}
    for r in alone:
        assert r["status"] == by_id[r["case_id"]]["status"] == "ok"
        assert (json.dumps(r["metrics"], sort_keys=True)  # (NaN != NaN: compare the text)
                == json.dumps(by_id[r["case_id"]]["metrics"], sort_keys=True))


def _tcp_cluster(tmp_path, n_workers: int):
    """A Dask scheduler and ``n_workers`` workers (one thread each) as separate processes
    (the ``dask scheduler`` / ``dask worker`` commands) talking over TCP on this host;
    returns the processes and the scheduler's address."""
    import subprocess
    import sys
    import time as _time

    pytest.importorskip("distributed")
    sfile = tmp_path / "scheduler.json"
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler",
                               "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--dashboard-address", ":0",
                               "--scheduler-file", str(sfile)], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    t0 = _time.monotonic()
    while not sfile.exists():
        assert _time.monotonic() - t0 < 60, "the Dask scheduler did not start"
        _time.sleep(0.2)
    _time.sleep(0.2)  # (the file is written whole; give it a moment anyway)
    address = json.loads(sfile.read_text())["address"]
    for _ in range(n_workers):
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
             "--nworkers", "1", "--no-dashboard", "--memory-limit", "0"], env=env,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    return procs, address


def test_dask_scheduler_and_workers_as_processes_over_tcp(local_run, tmp_path):
    """The sweep on a cluster whose scheduler and two workers are processes of their own
    (as on a real cluster, e.g. started by dask-jobqueue), reached by its tcp:// address
    (``--scheduler``): the same table as the local run, every case run in a worker
    process."""
    distributed = pytest.importorskip("distributed")
    spec_file, _, frame = local_run
    procs, address = _tcp_cluster(tmp_path, 2)
    try:
        assert address.startswith("tcp://127.0.0.1:")
        with distributed.Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=120)
            dframe = run_sweep(spec_file, tmp_path / "tcp", scheduler=client,
                               progress=False)
            worker_pids = set(client.run(os.getpid).values())
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            p.wait(timeout=30)
    assert dframe.attrs["ran"] == 4
    pids = {r["pid"] for r in records(tmp_path / "tcp").values()}
    assert pids <= worker_pids and os.getpid() not in pids
    pd.testing.assert_frame_equal(dframe[METRICS], frame[METRICS])


# ------------------------------------------------------------------------------------------
# The client's side: the jobs sent, the records back, the batch files, the table in memory
# ------------------------------------------------------------------------------------------
def asdict_dict(sc):
    """``Scenario.to_dict`` as ``dataclasses.asdict`` gives it (its deep copy)."""
    from dataclasses import asdict

    return {**asdict(sc), "load_steps": [list(s) for s in sc.load_steps]}


def test_case_dicts_are_the_scenarios_to_dict():
    """A case's dict holds its scenario's to_dict, whose field-by-field copy is what
    dataclasses.asdict gives, for every kind of sweep case (band lists, a fixed reference
    wind, parameters) and, through asdict itself, for a value it does not copy."""
    from dataclasses import replace

    spec = sweep_from_mapping({
        "base": {"duration": 30.0, "regulator": "f-reg",
                 "wind": {"kind": "normal", "band": [4.0, 12.0]}, "params": {"reg_k_fs": 5.0}},
        "factors": [{"seed": [0, 1], "regulator": ["f-reg", "c-reg"], "beta0": [-1.0, 3.3]},
                    {"kind": "extreme", "regulator": "p-reg", "spacing_m": [300.0, 500.0]}]})
    ref = sweep_from_mapping({"base": {"duration": 30.0, "wind": "normal"},
                              "factors": {"beta0": [-1.0, 6.0]}})
    cases = list(spec.cases) + list(ref.cases)
    assert len(cases) == 12
    for c in cases:
        d = c.to_dict()["scenario"]
        assert d == c.scenario.to_dict()
        assert type(d["load_steps"]) is list
        if isinstance(d["wind"], dict):  # a copy: the case's own settings stay as they are
            assert d["wind"] is not c.scenario.wind and d["params"] is not c.scenario.params
    band = spec.cases[0].to_dict()["scenario"]["wind"]["band"]
    assert band == [4.0, 12.0] and band is not spec.cases[0].scenario.wind["band"]
    odd = replace(spec.cases[0].scenario, wind={"kind": "normal", "seed": np.int64(3)})
    assert odd.to_dict() == asdict_dict(odd)  # a numpy value: through dataclasses.asdict
    for c in cases:  # the fast copy is what dataclasses.asdict gives
        assert c.scenario.to_dict() == asdict_dict(c.scenario)


def test_batch_file_keeps_what_it_wrote(tmp_path):
    """A batch file holds each record without its scenario and with its provenance, the
    non-JSON values (numpy numbers, infinities, NaN) as the project's encoder writes them;
    the records kept in memory are those the file reads back."""
    from wtcontrol.runtime.files import provenance

    plain = {"case_id": "a" * 12, "factors": {"seed": 1}, "scenario": {"name": "x"},
             "status": "ok", "events": [], "metrics": {"energy_MWh": 1.5, "n": 3},
             "wind": {"mean_ms": 8.5}, "t_end_s": 30.0, "provenance": provenance()}
    odd = {"case_id": "b" * 12, "factors": {"seed": 2}, "status": "stall",
           "events": [{"t": np.float64(2.5), "message": "m"}],
           "metrics": {"gm": math.inf, "pm": math.nan, "k": np.int64(4),
                       "x": np.float32(0.5)}}
    keep: dict = {}
    path = sweep_mod._write_batch(tmp_path, [plain, odd], keep=keep)
    data = json.loads(path.read_text())
    assert path.name.startswith("batch-") and set(data) == {"records", "provenance"}
    assert data["provenance"]["fingerprint"] == fingerprint()
    back = {r["case_id"]: r for r in data["records"]}
    assert "scenario" not in back["a" * 12] and back["a" * 12]["metrics"]["n"] == 3
    assert back["b" * 12]["metrics"] == {"gm": "inf", "pm": None, "k": 4, "x": 0.5}
    assert back["b" * 12]["provenance"]["fingerprint"] == fingerprint()
    assert json.loads(json.dumps(keep)) == back == sweep_mod._read_records(tmp_path)
    assert "scenario" in plain  # the caller's record is not changed
    # a plain record: the standard encoder's text of it, byte for byte
    text = json.dumps({k: v for k, v in plain.items() if k != "scenario"}, allow_nan=False)
    assert path.read_text().startswith('{"records": [' + text + ", ")


def test_wind_statistics_once_per_series():
    """A record's wind statistics: the series' own (mean, std, min, max), made once per
    read-only series and a new dict for each record; a writeable series is not kept."""
    from wtcontrol.models.wind import WindSeries

    t = np.arange(0.0, 61.0)
    w = WindSeries(t, 8.0 + np.sin(t / 7.0), "w", "test")
    want = {"name": "w", "mean_ms": w.mean, "std_ms": w.std, "min_ms": float(w.v.min()),
            "max_ms": float(w.v.max())}
    a, b = sweep_mod._wind_stats(w), sweep_mod._wind_stats(w)
    assert a == b == want and a is not b
    assert sweep_mod._WIND_STATS[id(w)][0] is w

    class Open:
        name = "open"
        t = np.arange(0.0, 3.0)
        v = np.array([1.0, 2.0, 3.0])
        mean, std = 2.0, float(np.std(v))

    assert sweep_mod._wind_stats(Open())["max_ms"] == 3.0
    assert all(hit[0].__class__ is not Open for hit in sweep_mod._WIND_STATS.values())


def test_batch_file_of_nan_metrics_is_the_encoders(tmp_path):
    """A map case's record (plain values, a NaN energy yield and infinities in its flat
    metrics and wind dicts) is written as to_jsonable writes it, byte for byte, with only
    those dicts replaced; one with a numpy value deeper down goes through to_jsonable."""
    from wtcontrol.runtime.files import provenance, to_jsonable

    prov = provenance()
    recs = [{"case_id": "c" * 12, "factors": {"seed": 3, "kind": "normal", "t_w": 2.1},
             "status": "ok", "events": [{"t": 1.0, "kind": "k", "message": "m"}],
             "metrics": {"energy_MWh": 1.5, "energy_yield": math.nan, "gm": -math.inf,
                         "pm": math.inf, "nadir_Hz": -0.0},
             "wind": {"mean_ms": 8.5, "std_ms": math.nan}, "t_end_s": 30.0,
             "provenance": prov},
            {"case_id": "d" * 12, "factors": {"seed": 4}, "status": "ok",
             "events": [{"t": np.float64(2.5)}], "metrics": {"energy_yield": math.nan},
             "provenance": prov}]
    keep: dict = {}
    path = sweep_mod._write_batch(tmp_path, recs, keep=keep)
    parts = ", ".join(json.dumps(to_jsonable(r), allow_nan=False) for r in recs)
    head = json.dumps(to_jsonable(prov), allow_nan=False)
    assert path.read_text() == '{"records": [' + parts + '], "provenance": ' + head + "}\n"
    assert keep == {r["case_id"]: to_jsonable(r) for r in recs}
    assert math.isnan(recs[0]["metrics"]["energy_yield"])  # the caller's record unchanged


def test_worker_records_come_back_without_what_the_client_has(tmp_path):
    """A worker's batch (_run_batch) comes back without the cases' factors and scenarios;
    the client puts the factors back; the table made from the records kept in memory is the
    one made from the files."""
    spec = sweep_from_mapping({"base": {"duration": 10.0},
                               "factors": {"beta0": [-1.0, 3.3], "seed": [0, 1]}})
    cases = list(spec.cases)
    light = sweep_mod._run_batch([c.to_dict() for c in cases])
    assert [r["case_id"] for r in light] == [c.id for c in cases]
    assert all("factors" not in r and "scenario" not in r for r in light)
    full = sweep_mod._with_factors(cases, light)
    assert [r["factors"] for r in full] == [c.factors for c in cases]
    assert [r["status"] for r in full] == ["ok"] * 4
    keep: dict = {}
    sweep_mod._write_batch(tmp_path, full[:3], keep=keep)
    sweep_mod._write_batch(tmp_path, full[3:], keep=keep)
    from_memory = sweep_mod.results_table(spec, tmp_path, _records=keep)
    from_files = sweep_mod.results_table(spec, tmp_path)
    pd.testing.assert_frame_equal(from_memory, from_files)
    # MPPT at 0° is each seed's energy reference: 1 for it, below 1 deloaded (Sec. 6.3)
    y = from_files.set_index(["seed", "beta0_deg"])["energy_yield"]
    assert (y.xs(-1.0, level=1) == 1.0).all() and (y.xs(3.3, level=1) < 1.0).all()
