"""The fast path's work on the two reference runs (600 s of c-reg at 3.3° in the 22 %
island): steps and right-hand-side evaluations near what the default policy
measured (BS23 at rtol 1e-5, the step cap at 0.95 of the stable step: normal wind 6635
steps, 19 910 evaluations, 1 rejected; extreme wind 6120 steps, 18 458 evaluations, 32
rejected).  In normal wind the steps are the cap's, 11 to each 1-s input interval (a cap
of 0.9 of the stable step makes it 12: 8.5 % more steps), so that count is held to 3 %; the
extreme wind's, partly the error control's, to 10 %.

The accuracy tests cannot see an error estimate that is too large -- the steps get smaller
and the run more accurate -- nor one too small within the tolerance's reach; the work does:
a factor 100 on the estimate takes 100^(1/3) = 4.6 times the steps.  The counts are
deterministic; the tolerances leave room for another machine's last-bit differences in the
error norm (the cap-held steps of normal wind are decided far from any threshold: 1
rejected step in 6635).
"""

from __future__ import annotations

import pytest

import wtcontrol as wt

MEASURED = {"normal": (6635, 19910), "extreme": (6120, 18458)}
REL = {"normal": 0.03, "extreme": 0.1}


@pytest.mark.parametrize("wind", sorted(MEASURED))
def test_default_policy_work_on_the_reference_runs(wind):
    asm = wt.build_island(regulator="c-reg")
    w = wt.reference_series(wind)
    res = wt.simulate(asm, wt.island_inputs(asm, w), 600.0, params={"pitch_beta0": 3.3})
    assert res.ok
    st = res.meta["integration"]
    assert res.meta["solver"]["method"] == "BS23" and not st["stiff_from_s"]
    steps, nfev = MEASURED[wind]
    assert st["steps"] == pytest.approx(steps, rel=REL[wind]), st
    assert st["nfev"] == pytest.approx(nfev, rel=REL[wind]), st
