"""The compiled-code cache follows the sources.

A copy of the package is edited -- one constant in a kernel helper of another file than the
kernel that calls it, the case numba's own ``cache=True`` misses -- and run in a fresh
process against the same cache folder: all three paths must see the edit.  The same runs
check that nothing is written inside the package tree.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

import wtcontrol
from wtcontrol.runtime import cache

PKG = Path(wtcontrol.__file__).resolve().parent

SCRIPT = r"""
import json, sys
import wtcontrol as wt
from wtcontrol.runtime.cache import cache_dir, fingerprint
asm = wt.build_turbine()
out = {"file": wt.__file__, "fingerprint": fingerprint(), "numba_dir": str(cache_dir("numba"))}
for path in ("fast", "fused", "interconnect"):
    r = wt.simulate(asm, {"v": {"steps": [(0.0, 8.0), (5.0, 9.0)]}}, 20.0, path=path)
    out[path] = {"omega": float(r["omega"][-1]), "c_p": float(r["c_p"][-1])}
json.dump(out, sys.stdout)
"""

# the analytic c_p surface's return in wtcontrol/aero.py (called by the aerodynamics kernel
# in wtcontrol/plants/rotor.py)
ANCHOR = "return _softplus(raw, cpv[9])"


def _snapshot(root: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(root)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in root.rglob("*") if p.is_file()}


def _run(src: Path, cache_root: Path, code: str, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(src), "WTCONTROL_CACHE": str(cache_root),
           "PYTHONDONTWRITEBYTECODE": "1", "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, *(["-c", code] if code else []), *args], env=env,
                          cwd=src.parent, capture_output=True, text=True, timeout=600,
                          check=False)


@pytest.fixture(scope="module")
def copied(tmp_path_factory) -> tuple[Path, Path]:
    base = tmp_path_factory.mktemp("pkgcopy")
    src = base / "src"
    shutil.copytree(PKG, src / "wtcontrol",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc"))
    return src, base / "cache"


def test_edit_in_another_file_reaches_all_three_paths(copied) -> None:
    src, cache_root = copied
    before = _snapshot(src)
    r1 = _run(src, cache_root, SCRIPT)
    assert r1.returncode == 0, r1.stderr
    a = json.loads(r1.stdout)
    assert Path(a["file"]).resolve().is_relative_to(src.resolve()), "ran the wrong package"
    # every path agrees before the edit (same model)
    for path in ("fused", "interconnect"):
        assert a[path]["omega"] == pytest.approx(a["fast"]["omega"], abs=1e-5)

    aero = src / "wtcontrol" / "models" / "aero.py"
    text = aero.read_text()
    assert ANCHOR in text, "update ANCHOR: the analytic c_p return in aero.py changed"
    aero.write_text(text.replace(ANCHOR, ANCHOR.replace("return ", "return 0.9 * ")))
    r2 = _run(src, cache_root, SCRIPT)
    assert r2.returncode == 0, r2.stderr
    b = json.loads(r2.stdout)
    assert b["fingerprint"] != a["fingerprint"]
    assert b["numba_dir"] != a["numba_dir"]
    for path in ("fast", "fused", "interconnect"):
        # 10 % less c_p: the MPPT rotor settles visibly slower on every path ...
        assert b[path]["omega"] < a[path]["omega"] - 5e-3, (path, a[path], b[path])
        # ... and the paths still agree with each other
        assert b[path]["omega"] == pytest.approx(b["fast"]["omega"], abs=1e-5)
    # nothing but the edited file changed inside the package tree
    after = _snapshot(src)
    changed = {k for k in set(before) | set(after) if before.get(k) != after.get(k)}
    assert changed == {"wtcontrol/models/aero.py"}


def test_commands_write_nothing_into_the_package(copied, tmp_path: Path) -> None:
    src, cache_root = copied
    before = _snapshot(src)
    r = _run(src, cache_root, "", "-m", "wtcontrol.cli", "demo", "--quick", "--out",
             str(tmp_path / "demo"))
    assert r.returncode == 0, r.stderr
    r = _run(src, cache_root, "", "-m", "wtcontrol.models.wind", "regenerate", "--out",
             str(tmp_path / "wind"), "extreme")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "wind" / "wind_extreme.csv").is_file()
    assert _snapshot(src) == before


def test_fingerprint_is_computed_once_per_process(monkeypatch) -> None:
    fp = cache.fingerprint()
    calls = []
    monkeypatch.setattr(Path, "read_bytes", lambda self: calls.append(self) or b"")
    assert cache.fingerprint() == fp
    assert calls == []


def test_prune_keeps_the_newest_folders(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("WTCONTROL_CACHE", str(tmp_path))
    old = []
    for i in range(6):
        d = tmp_path / f"{cache.LAYOUT_VERSION}-old{i}"
        d.mkdir()
        os.utime(d, (1e9 + i, 1e9 + i))  # long unused; old5 the most recent of them
        old.append(d)
    cur = tmp_path / f"{cache.LAYOUT_VERSION}-{cache.fingerprint()}"
    cur.mkdir()
    removed = cache.prune(keep=3)
    assert sorted(p.name for p in removed) == sorted(p.name for p in old[:4])
    assert {p.name for p in tmp_path.iterdir()} == {cur.name, old[4].name, old[5].name}


def test_prune_keeps_a_folder_in_use_beyond_keep(tmp_path: Path, monkeypatch) -> None:
    """A folder marked ten minutes ago (a process of another checkout still running) survives
    even when more than ``keep`` folders are newer; one unused for two days goes."""
    monkeypatch.setenv("WTCONTROL_CACHE", str(tmp_path))
    now = time.time()
    recent = []
    for i in range(4):
        d = tmp_path / f"{cache.LAYOUT_VERSION}-recent{i}"
        d.mkdir()
        os.utime(d, (now - 600 + i, now - 600 + i))
        recent.append(d)
    stale = tmp_path / f"{cache.LAYOUT_VERSION}-stale"
    stale.mkdir()
    os.utime(stale, (now - 2 * 86400, now - 2 * 86400))
    (tmp_path / f"{cache.LAYOUT_VERSION}-{cache.fingerprint()}").mkdir()
    removed = cache.prune(keep=2)
    assert [p.name for p in removed] == [stale.name]
    assert all(d.is_dir() for d in recent)
