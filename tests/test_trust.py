"""Results a user can trust: an independent reference path, provenance and
permissions of result files, errors a user can act on, the public API on every call."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import numpy as np
import pytest

import wtcontrol as wt
from wtcontrol.cli import main as cli
from wtcontrol.core.params import ParameterError
from wtcontrol.models.wind import WindDataError, read_wind_csv
from wtcontrol.runs.scenario import load_scenario
from wtcontrol.runtime.files import provenance, write_json_atomic, write_text_atomic


# ------------------------------------------------------------------------------------------
# item 2: the python-control paths report python-control's own outputs
# ------------------------------------------------------------------------------------------
class _Broken:
    """Stands in for the compiled fast path: any use is an error."""

    def __getattr__(self, name):
        raise AssertionError(f"the reference path used the fast path's {name}")


def test_interconnect_outputs_do_not_touch_the_fast_path() -> None:
    asm = wt.build_turbine(regulator="f-reg")
    inputs = {"v": {"steps": [(0.0, 9.0), (3.0, 10.0)]}, "f": 1.0}
    fast = wt.simulate(asm, inputs, 10.0)
    asm.__dict__["fast"] = _Broken()  # the cached compiled system
    ref = wt.simulate(asm, inputs, 10.0, path="interconnect")
    assert ref.ok
    # every signal of the fast path, on the same grid, from python-control's evaluation
    assert set(fast.signals) == set(ref.signals)
    np.testing.assert_array_equal(ref.t, fast.t)
    # each path within its tolerance of the exact solution: the fast path's BS23 at rtol
    # 1e-5 (measured against DOP853 at 1e-11: pitch 3.8e-5 deg of 1.09 deg, omega 3e-7 pu),
    # the interconnect's LSODA at 1e-6 (3e-6 deg)
    for name in ("omega", "P_g", "c_p", "lam", "P_aux", "omega_ref", "beta"):
        np.testing.assert_allclose(ref[name], fast[name], atol=1e-4, rtol=0, err_msg=name)


def test_interconnect_outputs_follow_the_blocks_not_the_fused_module() -> None:
    """A fault only in the fused evaluation shows up as a difference between paths."""
    asm = wt.build_turbine()
    fast = wt.simulate(asm, {"v": 8.0}, 5.0)
    real = asm.fast.outputs_grid

    def skewed(*args):  # (T, X, tu, U, p, w, idx[, out])
        return real(*args) * 1.01

    asm.fast.outputs_grid = skewed
    skew = wt.simulate(asm, {"v": 8.0}, 5.0)
    ref = wt.simulate(asm, {"v": 8.0}, 5.0, path="interconnect")
    assert skew["P_g"][-1] == pytest.approx(1.01 * fast["P_g"][-1])
    assert ref["P_g"][-1] == pytest.approx(fast["P_g"][-1], rel=1e-6)


# ------------------------------------------------------------------------------------------
# item 3: the public API works on every call
# ------------------------------------------------------------------------------------------
def test_lazy_names_resolve_once_and_stay_callable() -> None:
    for _ in range(2):
        assert callable(wt.simulate) and callable(wt.build_island)
    assert wt.simulate is wt.simulation.simulate
    assert wt.scenario.THESIS_OFFSETS["3.3°"] == 3.3
    with pytest.raises(AttributeError, match="no attribute 'simulat'"):
        wt.simulat  # noqa: B018


def test_no_module_shares_a_public_name() -> None:
    import pkgutil

    modules = {m.name.rsplit(".", 1)[-1] for m in pkgutil.iter_modules(wt.__path__)}
    assert not modules & set(wt._LAZY), modules & set(wt._LAZY)


# ------------------------------------------------------------------------------------------
# items 4 and 7: provenance, permissions, --version
# ------------------------------------------------------------------------------------------
def test_result_files_record_provenance_and_honour_the_umask(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        j = write_json_atomic(tmp_path / "a" / "summary.json", {"x": 1.0})
        t = write_text_atomic(tmp_path / "a" / "report.md", "# hi\n")
    finally:
        os.umask(old)
    for f in (j, t):
        assert stat.S_IMODE(f.stat().st_mode) == 0o644, f
    rec = json.loads(j.read_text())
    assert rec["provenance"] == provenance()
    assert rec["provenance"]["fingerprint"] == wt.cache.fingerprint()


def test_simulation_result_carries_the_fingerprint() -> None:
    res = wt.simulate(wt.build_turbine(), {"v": 8.0}, 2.0)
    assert res.meta["versions"]["fingerprint"] == wt.cache.fingerprint()


def test_version_flag(capsys) -> None:
    with pytest.raises(SystemExit) as e:
        cli(["--version"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith(f"wtcontrol {wt.__version__} (source fingerprint ")
    assert wt.cache.fingerprint() in out


# ------------------------------------------------------------------------------------------
# item 8: errors a user can act on
# ------------------------------------------------------------------------------------------
def test_out_pointing_at_a_file_is_an_input_error(tmp_path: Path, capsys) -> None:
    f = tmp_path / "results"
    f.write_text("not a folder")
    assert cli(["demo", "--quick", "--out", str(f)]) == 2
    err = capsys.readouterr().err
    assert "is a file, not a folder" in err and "Errno" not in err


def test_unknown_params_key_names_the_file_and_suggests(tmp_path: Path, capsys) -> None:
    sc = tmp_path / "s.toml"
    sc.write_text('regulator = "f-reg"\nduration = 10.0\n[params]\nreg_k_fss = 6.0\n')
    with pytest.raises(ParameterError) as e:
        load_scenario(sc)
    msg = str(e.value)
    assert str(sc) in msg and "[params]" in msg and "'reg_k_fss'" in msg
    assert "did you mean 'reg_k_fs'" in msg
    assert cli(["simulate", str(sc), "--out", str(tmp_path / "o")]) == 2
    assert "did you mean 'reg_k_fs'" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_wind_columns_by_header_name(tmp_path: Path) -> None:
    f = tmp_path / "w.csv"
    f.write_text("wind_ms,time_s\n8.0,0\n9.0,1\n10.0,2\n")
    w = read_wind_csv(f)
    np.testing.assert_array_equal(w.t, [0.0, 1.0, 2.0])
    np.testing.assert_array_equal(w.v, [8.0, 9.0, 10.0])
    f.write_text("quality,speed,t\n1,8.0,0\n1,9.0,1\n")
    np.testing.assert_array_equal(read_wind_csv(f).v, [8.0, 9.0])


def test_swapped_wind_columns_say_so(tmp_path: Path) -> None:
    f = tmp_path / "w.csv"
    f.write_text("8.0,0\n9.5,1\n7.0,2\n8.2,3\n")
    with pytest.raises(WindDataError, match="first column must be time"):
        read_wind_csv(f)
