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
