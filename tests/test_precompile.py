"""The cold-start helper process (wtcontrol.runtime.precompile).

The mechanism (lock, marker, waiting, failures) is tested on tiny stand-in targets in a
private cache folder; the real target, BS23, is checked on the suite's own cache: after a
fast-path run it is marked as compiled and no lock of this process is left.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
import time

import pytest

from wtcontrol.runtime import precompile as pc

TARGET = """
import os, time

class _Target:
    @property
    def dispatcher(self):
        time.sleep(float(os.environ.get("WT_TINY_SLEEP", "0.3")))
        if os.environ.get("WT_TINY_FAIL"):
            raise RuntimeError("the helper's compile failed")
        with open(os.environ["WT_TINY_OUT"], "a") as fh:
            fh.write("compiled\\n")
        return self

target = _Target()
"""


@pytest.fixture
def tiny(tmp_path, monkeypatch):
    """A stand-in target ``tiny`` compiled by the helper, in a private cache."""
    (tmp_path / "wt_tiny_target.py").write_text(textwrap.dedent(TARGET))
    monkeypatch.setenv("WTCONTROL_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    monkeypatch.setenv("WT_TINY_OUT", str(tmp_path / "out.txt"))
    monkeypatch.delenv("WTCONTROL_PRECOMPILE", raising=False)
    monkeypatch.setitem(pc.TARGETS, "tiny", ("wt_tiny_target", "target"))
    yield tmp_path
    pc._stop_helpers()


def _lock(name="tiny"):
    return pc._dir() / f"{name}.lock"


def test_one_helper_compiles_and_marks(tiny):
    assert pc.enabled() and pc.may_start()
    pc.start("tiny")
    assert pc.running("tiny")
    assert _lock().read_text() == str(__import__("os").getpid())
    pc.start("tiny")  # a second start while it runs: still the one helper
    assert len([n for n in pc._HELPERS if n == "tiny"]) == 1
    pc.wait("tiny")
    assert not pc.running("tiny")
    assert (pc._dir() / "tiny").exists()
    assert not _lock().exists()
    assert (tiny / "out.txt").read_text() == "compiled\n"
    pc.start("tiny")  # marked: no helper again
    assert not pc.running("tiny")
    assert (tiny / "out.txt").read_text() == "compiled\n"


def test_failed_helper_leaves_no_lock_and_no_marker(tiny, monkeypatch):
    monkeypatch.setenv("WT_TINY_FAIL", "1")
    pc.start("tiny")
    pc.wait("tiny")
    assert not _lock().exists()
    assert not (pc._dir() / "tiny").exists()  # the caller compiles it itself


def test_lock_of_a_dead_owner_is_taken_over(tiny):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    _lock().write_text(str(dead.pid))
    pc.start("tiny")
    assert pc.running("tiny")
    pc.wait("tiny")
    assert (pc._dir() / "tiny").exists()


def test_waits_for_another_process_helper(tiny):
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(1.0)"])
    try:
        _lock().write_text(str(other.pid))
        pc.start("tiny")  # the other process's helper is at work: none started here
        assert not pc.running("tiny")
        t0 = time.monotonic()
        pc.wait("tiny")  # returns when its owner is gone
        waited = time.monotonic() - t0
    finally:
        other.kill()
        other.wait()
    assert 0.2 < waited < pc.WAIT_S
    assert not (tiny / "out.txt").exists()


def test_off_switch(tiny, monkeypatch):
    monkeypatch.setenv("WTCONTROL_PRECOMPILE", "0")
    assert not pc.enabled()
    pc.start("tiny")
    assert not pc.running("tiny")
    assert not _lock().exists()


def test_bs23_marked_after_a_fast_run():
    """On the suite's cache: after a run on the default integrator, BS23 is marked as
    compiled there and this process holds no lock (its helper, if any, has ended)."""
    from wtcontrol.models.island import build_island, island_inputs
    from wtcontrol.simulation import simulate

    asm = build_island(regulator="f-reg", case="22%")
    res = simulate(asm, island_inputs(asm, 11.0), 5.0)
    assert res.ok and res.meta["path"] == "fast"
    assert (pc._dir() / "bs23").exists()
    assert not pc.running("bs23")
    assert not _lock("bs23").exists() or pc._lock_pid(_lock("bs23")) != __import__("os").getpid()


# -- once(): one process compiles, the others wait for its work ---------------------------

ONCE = """
import os, sys, time
from wtcontrol.runtime import precompile as pc
with pc.once("job"):
    t0 = time.monotonic()
    time.sleep(float(os.environ.get("WT_ONCE_SLEEP", "0.5")))
    with open(os.environ["WT_TINY_OUT"], "a") as fh:
        fh.write(f"{t0:.4f} {time.monotonic():.4f}\\n")
"""


def _intervals(path):
    return sorted(tuple(map(float, ln.split())) for ln in path.read_text().splitlines())


def test_once_runs_one_process_at_a_time_and_marks(tiny):
    """Two processes entering the same block: the second starts only after the first has
    left it (no two compiles side by side); then the marker is there and no lock."""
    procs = [subprocess.Popen([sys.executable, "-c", ONCE]) for _ in range(2)]
    for p in procs:
        assert p.wait(60) == 0
    (a0, a1), (b0, b1) = _intervals(tiny / "out.txt")
    assert b0 >= a1  # the later block began after the earlier ended
    assert (pc._dir() / "job").exists()
    assert not _lock("job").exists()


def test_once_after_the_marker_takes_no_lock(tiny, monkeypatch):
    pc.mark("job")
    calls = []
    monkeypatch.setattr(pc, "_take", lambda lock: calls.append(lock) or True)
    with pc.once("job"):
        pass
    assert calls == []


def test_once_failing_holder_leaves_no_lock_and_no_marker(tiny):
    with pytest.raises(RuntimeError, match="compile failed"):
        with pc.once("job"):
            assert _lock("job").read_text() == str(__import__("os").getpid())
            raise RuntimeError("compile failed")
    assert not _lock("job").exists()
    assert not (pc._dir() / "job").exists()


def test_once_takes_over_a_dead_owners_lock(tiny):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    _lock("job").write_text(str(dead.pid))
    t0 = time.monotonic()
    with pc.once("job"):
        assert _lock("job").read_text() == str(__import__("os").getpid())
    assert time.monotonic() - t0 < 1.0  # no waiting for a process that is gone
    assert (pc._dir() / "job").exists()


def test_once_waits_for_a_live_owner_then_runs(tiny):
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(1.0)"])
    try:
        _lock("job").write_text(str(other.pid))
        t0 = time.monotonic()
        with pc.once("job"):  # returns when its owner is gone; the block still runs
            waited = time.monotonic() - t0
    finally:
        other.kill()
        other.wait()
    assert 0.2 < waited < pc.WAIT_S
    assert not (pc._dir() / "job").exists()  # this process did not hold the lock


def test_once_off_switch(tiny, monkeypatch):
    monkeypatch.setenv("WTCONTROL_PRECOMPILE", "0")
    with pc.once("job"):
        assert not _lock("job").exists()
    assert not (pc._dir() / "job").exists()


def test_generated_kernels_marked_after_a_fast_run():
    """On the suite's cache: a fast-path run marks its generated module (the right-hand
    side) and the shared output evaluation (wtcontrol.engine.grid) as compiled, and leaves
    no lock of this process."""
    import os

    from wtcontrol.models.island import build_island, island_inputs
    from wtcontrol.simulation import simulate

    asm = build_island(regulator="f-reg", case="22%")
    res = simulate(asm, island_inputs(asm, 11.0), 5.0)
    assert res.ok and res.meta["path"] == "fast"
    name = asm.fast.module.__name__
    for what in (name, "wtcontrol.engine.grid.grid_by_rhs"):
        assert (pc._dir() / what).exists(), what
        lock = _lock(what)
        assert not lock.exists() or pc._lock_pid(lock) != os.getpid()
