"""The ``WTCONTROL_*`` settings (wtcontrol.runtime.settings): one reader, its defaults, the
words a boolean accepts, and a clear error for any other value."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from wtcontrol.core.errors import EXIT_INPUT, WtcontrolError
from wtcontrol.runtime import cache, precompile
from wtcontrol.runtime.settings import SETTINGS, Settings, SettingsError, settings


def test_defaults(tmp_path: Path) -> None:
    s = settings({"XDG_CACHE_HOME": str(tmp_path)})
    assert s == Settings(cache=tmp_path / "wtcontrol", no_jit=False, precompile=True)
    assert settings({}).cache == Path.home() / ".cache" / "wtcontrol"
    # empty means unset
    assert settings({"WTCONTROL_CACHE": " ", "WTCONTROL_NO_JIT": "", "XDG_CACHE_HOME": str(
        tmp_path)}) == s


@pytest.mark.parametrize("word, value", [("1", True), ("true", True), ("Yes", True),
                                         (" on ", True), ("0", False), ("FALSE", False),
                                         ("no", False), ("off", False)])
def test_boolean_words(word: str, value: bool) -> None:
    assert settings({"WTCONTROL_NO_JIT": word}).no_jit is value
    assert settings({"WTCONTROL_PRECOMPILE": word}).precompile is value


@pytest.mark.parametrize("name", ["WTCONTROL_NO_JIT", "WTCONTROL_PRECOMPILE"])
@pytest.mark.parametrize("word", ["2", "maybe", "nope", "-1"])
def test_a_bad_boolean_names_the_variable_and_the_value(name: str, word: str) -> None:
    with pytest.raises(SettingsError, match=rf"{name}={word!r}: expected one of 1, true"):
        settings({name: word})
    assert issubclass(SettingsError, WtcontrolError) and issubclass(SettingsError, ValueError)
    assert SettingsError.exit_code == EXIT_INPUT


def test_cache_path(tmp_path: Path) -> None:
    assert settings({"WTCONTROL_CACHE": str(tmp_path / "c")}).cache == tmp_path / "c"
    assert settings({"WTCONTROL_CACHE": "~/x"}).cache == Path.home() / "x"
    f = tmp_path / "a-file"
    f.write_text("")
    with pytest.raises(SettingsError, match="WTCONTROL_CACHE=.*is not a folder"):
        settings({"WTCONTROL_CACHE": str(f)})


def test_the_modules_read_the_settings(monkeypatch, tmp_path: Path) -> None:
    monkeypatch.setenv("WTCONTROL_CACHE", str(tmp_path / "root"))
    assert cache.cache_root() == tmp_path / "root"
    monkeypatch.setenv("WTCONTROL_PRECOMPILE", "off")
    assert precompile.enabled() is False
    monkeypatch.setenv("WTCONTROL_PRECOMPILE", "sometimes")
    with pytest.raises(SettingsError, match="WTCONTROL_PRECOMPILE"):
        precompile.enabled()


def test_every_variable_the_package_reads_is_declared() -> None:
    """No module reads a WTCONTROL_* variable from os.environ but the settings module (the
    cold-start helper only sets its own WTCONTROL_PRECOMPILE)."""
    pkg = Path(cache.__file__).resolve().parents[1]
    readers = []
    for path in sorted(pkg.rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        if path.name == "settings.py":
            continue
        for line in text.splitlines():
            if "WTCONTROL_" in line and ("environ.get" in line or "getenv" in line):
                readers.append(f"{path.relative_to(pkg)}: {line.strip()}")
    assert readers == []
    assert [s.env for s in SETTINGS] == ["WTCONTROL_CACHE", "WTCONTROL_NO_JIT",
                                         "WTCONTROL_PRECOMPILE", "WTCONTROL_RESULT_CACHE",
                                         "WTCONTROL_RESULT_DIR"]
    assert [s.field for s in SETTINGS] == list(Settings.__dataclass_fields__)


def test_import_fails_clearly_on_a_bad_value() -> None:
    env = dict(os.environ, WTCONTROL_NO_JIT="maybe")
    r = subprocess.run([sys.executable, "-c", "import wtcontrol.runtime.jit"],
                       capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode != 0
    assert "SettingsError: environment variable WTCONTROL_NO_JIT='maybe'" in r.stderr
