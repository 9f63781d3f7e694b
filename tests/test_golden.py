"""Golden traces of one case per study system (issue 10, item 9): a model change shows up
as a diff, column by column, with the time of the first difference."""

from __future__ import annotations

import numpy as np
import pytest
from golden_cases import CASES, GOLDEN_DIR, read_golden, run_case, tolerance


@pytest.mark.parametrize("name", sorted(CASES))
def test_golden_trace(name: str) -> None:
    path = GOLDEN_DIR / f"{name}.csv"
    assert path.is_file(), f"{path} missing: run python tests/golden_cases.py"
    t_ref, ref = read_golden(name)
    t, now = run_case(name)
    np.testing.assert_array_equal(t, t_ref)
    assert set(now) == set(ref)
    diffs = []
    for col in ref:
        tol = tolerance(col)
        bad = np.flatnonzero(np.abs(now[col] - ref[col]) > tol)
        if bad.size:
            k = int(bad[0])
            diffs.append(f"{col}: first off at t = {t[k]:g} s ({now[col][k]:.6g} against "
                         f"{ref[col][k]:.6g}, tolerance {tol:g}); max diff "
                         f"{np.max(np.abs(now[col] - ref[col])):.3g} over {bad.size} samples")
    assert not diffs, (f"{name} differs from {path.name} (a model change? regenerate with "
                       "python tests/golden_cases.py and say why in the commit):\n"
                       + "\n".join(diffs))
