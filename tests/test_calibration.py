"""The one declared calibration: T_w against the Sec. 6.3.1 MPPT nadir."""

from __future__ import annotations

import numpy as np
import pytest

from wtcontrol.analysis import calibration
from wtcontrol.models import wind
from wtcontrol.models.plants.hydro import T_W_CALIBRATED, HydroParams


def test_calibration_is_declared() -> None:
    assert calibration.ANCHOR["target_Hz"] == 49.6
    assert "6.3.1" in calibration.ANCHOR["source"]
    assert calibration.RESULT["t_w_s"] == pytest.approx(T_W_CALIBRATED, abs=0.01)
    src = [f for f in HydroParams.describe() if f["name"] == "hydro_t_w"][0]["source"]
    assert "calibrated" in src and "49.6 Hz" in src and "6.3.1" in src
    text = calibration.describe()
    assert f"T_w = {T_W_CALIBRATED:g} s" in text and "49.6 Hz" in text


def test_calibrated_default_reproduces_the_anchor() -> None:
    """The default model still meets the anchor it was calibrated to, and the knob is the
    one that moves it.  12 of the 50 calibration seeds (deterministic runs): their median
    nadir is 49.5726 Hz at the default T_w = 2.28 s (the 50-seed median 49.600 Hz at the
    2.276 s found; the nadirs spread 49.44-49.70 Hz over the seeds, so a median of 12 sits
    within ~0.04 Hz of the 50 seeds'); 0.005 Hz is ~0.02 s of T_w, so a change to the island
    or the farm that moves the dips shows here.  T_w
    0.3 s shorter or longer moves the median by ~0.05 Hz (measured +0.075 / -0.083 Hz), the
    right way (a longer water column, a slower governor, deeper dips)."""
    med = np.median(list(calibration.mppt_nadirs(seeds=range(12)).values()))
    assert med == pytest.approx(49.6, abs=0.04)
    assert med == pytest.approx(49.5726, abs=0.005)
    short = np.median(list(calibration.mppt_nadirs(T_W_CALIBRATED - 0.3, range(12)).values()))
    long_ = np.median(list(calibration.mppt_nadirs(T_W_CALIBRATED + 0.3, range(12)).values()))
    assert short > med + 0.04 and long_ < med - 0.04


def test_reference_series_is_representative() -> None:
    # the shipped normal series is the median-nadir seed: the upper of the two middle seeds
    # of 50, so its nadir lies within half their gap of the 50-seed median (0.006 Hz at
    # the default T_w); 0.01 Hz is 4 % of the seeds' 5-95 % spread (0.27 Hz)
    seed = wind.REFERENCE_SEEDS["normal"]
    nad = calibration.mppt_nadirs(seeds=[seed])[seed]
    assert nad == pytest.approx(calibration.RESULT["median_nadir_Hz"], abs=0.01)


@pytest.mark.slow
def test_calibration_and_reference_seeds_reproduce() -> None:
    # the full procedure (~100 coherent fields, ~400 island runs): the same T_w to 0.01 s and
    # the same median-nadir reference seeds
    res = calibration.calibrate()
    assert res["t_w_s"] == pytest.approx(calibration.RESULT["t_w_s"], abs=0.01)
    refs = calibration.reference_seeds()
    assert refs["normal"]["seed"] == wind.REFERENCE_SEEDS["normal"]
    assert refs["extreme"]["seed"] == wind.REFERENCE_SEEDS["extreme"]
