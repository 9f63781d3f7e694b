"""Progress of long stages: a bar on a terminal, one line per stage
when piped."""

from __future__ import annotations

import subprocess
import sys

import pytest

from wtcontrol.runs.scenario import Scenario, run_many
from wtcontrol.runtime import progress


def _cases():
    return [Scenario(name=f"t{i}", system="turbine", wind="normal_turbine", duration=5.0)
            for i in range(2)]


def test_piped_stage_logs_one_line_and_no_bar(capsys) -> None:
    """capsys is not a TTY: the piped case."""
    with progress.stage("two turbines") as st:
        out = run_many(_cases(), workers=1, desc="cases")
        st.note = f"{len(out)} cases"
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "\r" not in err and "cases:" not in err  # no tqdm bar
    assert err.startswith("wtcontrol: two turbines: done in ") and err.endswith(
        " s (2 cases)\n")
    assert st.seconds is not None and st.seconds > 0


def test_failed_stage_says_so_and_raises(capsys) -> None:
    with pytest.raises(ValueError, match="boom"), progress.stage("bad"):
        raise ValueError("boom")
    err = capsys.readouterr().err
    assert err.startswith("wtcontrol: bad: failed after ") and "ValueError: boom" in err


def test_disabled_writes_nothing(capsys) -> None:
    with progress.stage("quiet", enabled=False):
        run_many(_cases()[:1], workers=1, progress=False)
    assert capsys.readouterr().err == ""


def test_terminal_shows_a_bar(capsys, monkeypatch) -> None:
    monkeypatch.setattr(progress, "is_tty", lambda stream=None: True)
    with progress.stage("on a terminal"):
        b = progress.bar(3, "steps", unit="step")
        assert not b.disable
        for _ in range(3):
            b.update()
        b.close()
    err = capsys.readouterr().err
    assert "steps: 100%" in err and "3/3" in err  # tqdm's bar
    assert "wtcontrol: on a terminal: done in " in err


def test_piped_subprocess() -> None:
    """A real pipe: stderr of a child process."""
    code = ("from wtcontrol.runtime import progress\n"
            "for name in ('a', 'b'):\n"
            "    with progress.stage(name):\n"
            "        b = progress.bar(5, name)\n"
            "        [b.update() for _ in range(5)]\n"
            "        b.close()\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       check=True, timeout=60)
    lines = r.stderr.splitlines()
    assert len(lines) == 2 and "\r" not in r.stderr
    assert lines[0].startswith("wtcontrol: a: done in ") and lines[1].startswith(
        "wtcontrol: b: done in ")
