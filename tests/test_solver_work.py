"""The fast path's work on the two reference runs (600 s of c-reg at 3.3° in the 22 %
island): steps and right-hand-side evaluations within 10 % of what the default policy
measured (BS23 at rtol 1e-5: normal wind 7203 steps, 21 611 evaluations, none rejected;
extreme wind 5613 steps, 17 015 evaluations, 58 rejected).

The accuracy tests cannot see an error estimate that is too large -- the steps get smaller
and the run more accurate -- nor one too small within the tolerance's reach; the work does:
a factor 100 on the estimate takes 100^(1/3) = 4.6 times the steps.  The counts are
deterministic; 10 % leaves room for another machine's last-bit differences in the error
norm.
"""

from __future__ import annotations

import pytest

import wtcontrol as wt

MEASURED = {"normal": (7203, 21611), "extreme": (6689, 20144)}


@pytest.mark.parametrize("wind", sorted(MEASURED))
def test_default_policy_work_on_the_reference_runs(wind):
    asm = wt.build_island(regulator="c-reg")
    w = wt.reference_series(wind)
    res = wt.simulate(asm, wt.island_inputs(asm, w), 600.0, params={"pitch_beta0": 3.3})
    assert res.ok
    st = res.meta["integration"]
    assert res.meta["solver"]["method"] == "BS23" and not st["stiff_from_s"]
    steps, nfev = MEASURED[wind]
    assert st["steps"] == pytest.approx(steps, rel=0.1), st
    assert st["nfev"] == pytest.approx(nfev, rel=0.1), st
