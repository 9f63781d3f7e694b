"""Tests for wtcontrol.testing: each check passes where the requirement
holds, fails where it does not, and its message says what, by how much and when.  Hand-made
traces with known answers; one island run for the stability check."""

from __future__ import annotations

import numpy as np
import pytest

from wtcontrol.models.island import build_island
from wtcontrol.simulation import Result
from wtcontrol.testing import (
    assert_energy_yield,
    assert_frequency_in_band,
    assert_nadir_above,
    assert_rocof_below,
    assert_stable,
    check_frequency_in_band,
    check_nadir_above,
    check_rocof_below,
)

T = np.linspace(0.0, 100.0, 1001)  # [s], 0.1-s samples


def _dip():
    # 50 Hz, a linear fall to 49.5 Hz over 10-12 s (-0.25 Hz/s), flat to 14 s, back by 16 s
    f = np.interp(T, [0, 10, 12, 14, 16, 100], [50, 50, 49.5, 49.5, 50, 50])
    return T, f


def test_band_share_and_when():
    t, f = _dip()
    # below 49.9 Hz from 10.4 to 15.6 s: 5.2 s of 100 s outside, 94.8 % inside
    c = check_frequency_in_band((t, f), 49.9, 50.1, share=0.94)
    assert c and c.value == pytest.approx(1 - 5.2 / 100, abs=1e-9)
    assert not check_frequency_in_band((t, f), 49.9, 50.1, share=0.95)
    with pytest.raises(AssertionError, match=r"94\.80 % of 100 s, required 96\.00 %: short "
                                             r"by 1\.20 points \(1\.2 s\); longest excursion "
                                             r".*from t = 10\.5 s to 15\.5 s, reaching "
                                             r"49\.500 Hz at t = 12\.0 s"):
        assert_frequency_in_band((t, f), 49.9, 50.1, share=0.96)


def test_nadir():
    # below 49.6 Hz from 11.6 to 14.4 s (2.8 s); the first sample strictly below: 11.7 s
    t, f = _dip()
    assert check_nadir_above((t, f), 49.4)
    with pytest.raises(AssertionError, match=r"nadir 49\.500 Hz at t = 12\.00 s, limit "
                                             r"49\.6 Hz: 0\.100 Hz below it, first at "
                                             r"t = 11\.70 s, for 2\.80 s"):
        assert_nadir_above((t, f), 49.6)


def test_rocof():
    t, f = _dip()
    c = check_rocof_below((t, f), 0.3)
    assert c and c.value == pytest.approx(0.25, rel=1e-9)  # a ramp gives its slope exactly
    assert 10.0 <= c.t <= 16.0
    with pytest.raises(AssertionError, match=r"peaks at 0\.250 Hz/s around t = 1[0-6]\.\d\d "
                                             r"s, limit 0\.2 Hz/s: 0\.050 Hz/s \(25 %\) over"):
        assert_rocof_below((t, f), 0.2)


def _res(p):
    return Result(T, {"P_g": p}, {}, "ok", [], {}, {"base_MVA": 61.5})


def test_energy_yield():
    ref, run = _res(np.full(T.size, 0.5)), _res(np.full(T.size, 0.45))
    assert_energy_yield(run, ref, 0.9)
    with pytest.raises(AssertionError, match=r"90\.00 % of the reference's .* MWh, required "
                                             r"95\.00 %: short by 5\.00 points"):
        assert_energy_yield(run, ref, 0.95)


def test_stable_with_margins():
    asm = build_island(regulator="f-reg")
    u = {"v": 9.0, "P_load": 203.0}
    c = assert_stable(asm, u, gm=2.0, pm_deg=20.0)
    # the frequency loop's gain margin is 2.22 at the calibrated T_w = 2.28 s (3.67 at
    # T_w = 1.5 s): asking for 5 fails and names the loop and the shortfall
    with pytest.raises(AssertionError, match=r"loop 'frequency' gain margin 2\.22 < 5 "
                                             r"\(short by 2\.78\)"):
        assert_stable(c.details["analysis"].opp, gm=5.0, pm_deg=20.0, loops=["frequency"])
