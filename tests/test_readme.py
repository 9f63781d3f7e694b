"""The README's "Your own regulator" block runs (twice in one process: a second run must not
depend on what the first left behind)."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def _block(title: str) -> str:
    text = README.read_text(encoding="utf-8")
    sec = text.split(f"### {title}\n", 1)[1]
    m = re.search(r"```python\n(.*?)```", sec, re.S)
    assert m, f"no python block under {title!r}"
    return m.group(1)


def test_own_regulator_block_runs_twice():
    code = _block("Your own regulator")
    assert len(code.strip().splitlines()) <= 10  # "the plug in ten lines"
    for _ in range(2):
        ns: dict = {}
        exec(compile(code, str(README), "exec"), ns)  # noqa: S102 - our own README
        res = ns["res"]
        assert res.ok and res.meta["path"] == "fast"
        assert res["P_aux"].max() > 0.0
