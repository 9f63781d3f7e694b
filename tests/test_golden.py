"""Golden traces of one case per study system: a model change shows up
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


def test_golden_cases_reach_the_limits():
    """The cases added for the model's limits reach them (read from the stored traces, so a
    regenerated file that no longer does is caught): the pitch rides its 8 deg/s rate limit
    (PitchParams.rate_max) for at least 0.5 s and never exceeds it by more than the grid's
    interpolation (1e-3 deg/s); the black start settles more than 5 Hz above nominal; the
    extreme wind takes P-reg at 3.3 deg below the 49.5 Hz limit (49.16 Hz on the reference
    series; Sec. 6.4.2); the 36 % island runs without G2 and G5."""
    from wtcontrol.core.params import PitchParams

    rate = PitchParams().rate_max
    t, c = read_golden("turbine_pitch_rate_limit")
    r = np.abs(np.diff(c["beta_deg"]) / np.diff(t))
    assert r.max() <= rate + 1e-3
    assert np.sum(r > rate - 1e-3) * float(t[1] - t[0]) >= 0.5
    t, c = read_golden("black_start_mppt_off_nominal")
    assert c["f_Hz"][-1] > 55.0 and abs(c["f_Hz"][-1] - c["f_Hz"][-20]) < 1e-3
    t, c = read_golden("island_preg_3p3_extreme")
    assert c["f_Hz"].min() < 49.5
    t, c = read_golden("island36_freg_3p3")
    assert "P_h6_MW" in c and not {"P_h2_MW", "P_h5_MW"} & set(c)
    t, c = read_golden("island_mppt_d_load_step")
    from golden_cases import D_LOAD

    assert D_LOAD > 0.0
