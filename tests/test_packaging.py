"""What pyproject.toml promises a user: the ``notebooks`` extra brings
JupyterLab, so ``pip install -e ".[notebooks]" && jupyter lab`` opens the walk-throughs."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _name(req: str) -> str:
    """The distribution name of a requirement string (PEP 508), normalised (PEP 503)."""
    m = re.match(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)", req)
    assert m, req
    return re.sub(r"[-_.]+", "-", m.group(1)).lower()


@pytest.fixture(scope="module")
def project() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]


def test_notebooks_extra_installs_jupyterlab_and_a_kernel(project):
    extra = {_name(r) for r in project["optional-dependencies"]["notebooks"]}
    assert {"jupyterlab", "ipykernel", "jupytext"} <= extra
    # the test extra (CI) stays light: JupyterLab is not needed to execute the notebooks
    assert "jupyterlab" not in {_name(r) for r in project["optional-dependencies"]["test"]}


def test_readmes_give_the_documented_command():
    cmd = 'pip install -e ".[notebooks]"'
    for readme in (ROOT / "README.md", ROOT / "notebooks" / "README.md"):
        text = readme.read_text(encoding="utf-8")
        assert cmd in text and "jupyter lab notebooks/" in text, readme


def test_jupyter_lab_entry_point_when_installed():
    try:
        dist = metadata.distribution("jupyterlab")
    except metadata.PackageNotFoundError:
        pytest.skip('jupyterlab is not installed here (pip install -e ".[notebooks]")')
    eps = {ep.name: ep for ep in dist.entry_points if ep.group == "console_scripts"}
    assert "jupyter-lab" in eps, sorted(eps)
    main = eps["jupyter-lab"].load()  # the entry point resolves to a callable
    assert callable(main)
    # `jupyter lab` dispatches to the jupyter-lab script next to this interpreter
    out = subprocess.run([sys.executable, "-m", "jupyterlab", "--version"], capture_output=True,
                         text=True, timeout=120, check=True).stdout.strip()
    assert out == dist.version
